#!/usr/bin/env bash
# The service's load measurement (issue 5): the load generator `examples/load.rs` against
# a `dcr serve` this script starts on a free port with a fresh SQLite database (or against
# $DCR_URL / --url). Prints the unloaded round-trip latency (median, p90), the sustained
# throughput (jobs/s) and the `GET /v1/jobs/{id}` latency percentiles under that load, and
# for a server it started the CPU time that server used meanwhile.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
    cat <<'USAGE'
Usage: scripts/load.sh [options]

  --url URL          measure a server that is already running (default: $DCR_URL if set,
                     else start target/release/dcr serve on a free loopback port)
  --workers N        worker tasks of the server started here (default 2)
  --bin PATH         the dcr binary to start (default target/release/dcr), e.g. an older
                     build to compare with
  --rate R           jobs submitted per second in the sustained phase (default 200)
  --duration S       length of the sustained phase in seconds (default 10)
  --concurrency C    client tasks submitting (default 16)
  --max-points P     max_points of the submitted job (default 500)
  --sample-rate HZ   sample_rate_hz of the submitted job (default 10000)
  --no-traces        submit the job with `traces: false` (no shaking-wrench traces in
                     its result)
  --distinct         give every sustained-phase job its own engine (the block's centre of
                     gravity moved by a micrometre each), so none finds its decomposition in
                     the server's evaluation cache
  -h, --help         this text

The job is the paper preset, VS Nelder-Mead balancing, analyses off. Phase 1 makes 30
sequential POST -> GET ?wait_s -> result round trips; phase 2 submits at the given rate
while another task polls job records. Builds the binaries with cargo first.
Example: scripts/load.sh --workers 8 --rate 200 --duration 10
USAGE
}

url=${DCR_URL:-}
workers=2
rate=200
duration=10
concurrency=16
max_points=500
sample_rate=10000
distinct=
no_traces=
bin=
while [ $# -gt 0 ]; do
    case $1 in
        --url) url=$2; shift 2 ;;
        --workers) workers=$2; shift 2 ;;
        --bin) bin=$2; shift 2 ;;
        --rate) rate=$2; shift 2 ;;
        --duration) duration=$2; shift 2 ;;
        --concurrency) concurrency=$2; shift 2 ;;
        --max-points) max_points=$2; shift 2 ;;
        --sample-rate) sample_rate=$2; shift 2 ;;
        --distinct) distinct=distinct; shift ;;
        --no-traces) no_traces=no-traces; shift ;;
        -h | --help) usage; exit 0 ;;
        *) echo "unknown argument: $1" >&2; usage >&2; exit 2 ;;
    esac
done

target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --bin dcr --example load

if [ -z "$url" ]; then
    dir=$(mktemp -d)
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    "${bin:-$target/release/dcr}" serve --bind "127.0.0.1:$port" --database "sqlite://$dir/dcr.sqlite" \
        --workers "$workers" >"$dir/serve.log" 2>&1 &
    server=$!
    trap 'kill $server 2>/dev/null || true; wait $server 2>/dev/null || true; rm -rf "$dir"' EXIT
    url="http://127.0.0.1:$port"
    for _ in $(seq 150); do
        curl -fs "$url/readyz" >/dev/null && break
        kill -0 "$server" 2>/dev/null || { cat "$dir/serve.log" >&2; exit 1; }
        sleep 0.1
    done
    echo "server: $url, $workers workers, SQLite in $dir"
    cpu_before=$(awk '{print $14 + $15}' "/proc/$server/stat")
else
    echo "server: $url"
fi
echo "load: $rate jobs/s for $duration s from $concurrency clients (max_points $max_points, sample rate $sample_rate Hz${distinct:+, a distinct engine per job}${no_traces:+, traces: false})"
"$target/release/examples/load" "$url" "$rate" "$duration" "$concurrency" "$max_points" "$sample_rate" $distinct $no_traces
if [ -n "${cpu_before:-}" ]; then
    # utime + stime of the server, in clock ticks, over the measurement.
    cpu_after=$(awk '{print $14 + $15}' "/proc/$server/stat")
    awk -v a="$cpu_before" -v b="$cpu_after" -v hz="$(getconf CLK_TCK)" \
        'BEGIN {printf "server CPU during the measurement: %.2f s (user + system)\n", (b - a) / hz}'
fi
