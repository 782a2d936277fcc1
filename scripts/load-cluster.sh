#!/usr/bin/env bash
# The multi-node load measurement: NODES `dcr serve` nodes on one PostgreSQL schema (fresh,
# dropped afterwards), the load generator (examples/load.rs) submitting round-robin to all
# of them. Prints the unloaded round trip, sustained jobs/s, GET latency under load and the
# claim latency (created → started).
#
#   scripts/load-cluster.sh [NODES] [RATE_PER_S] [DURATION_S]     (defaults 3 200 10)
#
# Environment: DCR_PG_URL (default postgres://postgres@127.0.0.1:5432/test), WORKERS (per
# node; default the core count), BASE_PORT (default 8090).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
    sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
fi
nodes="${1:-3}" rate="${2:-200}" duration="${3:-10}"
pg="${DCR_PG_URL:-postgres://postgres@127.0.0.1:5432/test}"
base_port="${BASE_PORT:-8090}"
cargo build --release --quiet --bin dcr --example load
schema="dcr_load_$(date +%s)_$$"
psql "$pg" -qc "CREATE SCHEMA $schema"
sep='?'; [[ "$pg" == *\?* ]] && sep='&'
url="$pg${sep}options=-c%20search_path%3D$schema"
logs="$(mktemp -d)"
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    psql "$pg" -qc "DROP SCHEMA IF EXISTS $schema CASCADE" 2>/dev/null || true
}
trap cleanup EXIT
urls=()
for i in $(seq 1 "$nodes"); do
    port=$((base_port + i))
    DCR_DATABASE_URL="$url" target/release/dcr serve --bind "127.0.0.1:$port" --node "n$i" \
        ${WORKERS:+--workers "$WORKERS"} >"$logs/n$i.log" 2>&1 &
    pids+=("$!")
    urls+=("http://127.0.0.1:$port")
done
for u in "${urls[@]}"; do
    for _ in $(seq 200); do curl -sf "$u/readyz" >/dev/null && break; sleep 0.1; done
    curl -sf "$u/readyz" >/dev/null || { echo "node $u did not start; logs in $logs" >&2; exit 1; }
done
joined=$(IFS=,; echo "${urls[*]}")
echo "$nodes node(s) on schema $schema: $joined"
target/release/examples/load "$joined" "$rate" "$duration" 16
for i in $(seq 1 "$nodes"); do
    n=$(curl -sf "http://127.0.0.1:$((base_port + i))/metrics" | sed -n 's/^dcr_job_duration_seconds_count //p')
    echo "node n$i finished ${n:-0} jobs"
done
