#!/usr/bin/env bash
# A curl session against a running `dcr serve`: submit the paper preset as a balancing job
# (VS and CS compared, every analysis on), long-poll it with `?wait_s`, fetch the result,
# print its main tables, and save a plot.
#
#   cargo run --release -- serve            # in one terminal
#   scripts/demo.sh                         # in another
#
# Environment: DCR_URL (default http://127.0.0.1:8080), DCR_TOKEN (a bearer token, when the
# server has --auth-tokens), DCR_DEMO_OUT (directory for result.json and the plot; default
# a new temporary directory). Needs curl; prints the tables with jq, else with python3.
set -euo pipefail
url=${DCR_URL:-http://127.0.0.1:8080}
url=${url%/}
out=${DCR_DEMO_OUT:-$(mktemp -d -t dcr-demo.XXXXXX)}
mkdir -p "$out"
auth=()
if [ -n "${DCR_TOKEN:-}" ]; then auth=(-H "Authorization: Bearer $DCR_TOKEN"); fi

# Pulls one top-level string member out of a JSON object without jq.
field() { sed -n "s/.*\"$1\":\"\([^\"]*\)\".*/\1/p"; }

echo "== POST $url/v1/jobs (paper preset, balance, compare VS and CS)"
job=$(curl -fsS "${auth[@]}" -X POST "$url/v1/jobs" -H 'Content-Type: application/json' \
    -d '{"preset": "paper", "balance": {"mode": "vs", "compare": true}}')
id=$(printf '%s' "$job" | field id)
[ -n "$id" ] || { echo "no job id in: $job" >&2; exit 1; }
echo "job $id: $(printf '%s' "$job" | field status)"

status=""
for _ in $(seq 30); do
    record=$(curl -fsS "${auth[@]}" "$url/v1/jobs/$id?wait_s=10")
    status=$(printf '%s' "$record" | field status)
    echo "== GET /v1/jobs/$id?wait_s=10: $status"
    case $status in succeeded | failed | cancelled) break ;; esac
done
if [ "$status" != succeeded ]; then
    echo "the job did not succeed: $record" >&2
    exit 1
fi

curl -fsS "${auth[@]}" "$url/v1/jobs/$id/result" -o "$out/result.json"
echo "== GET /v1/jobs/$id/result: $(wc -c <"$out/result.json") bytes in $out/result.json"
if command -v jq >/dev/null; then
    jq -r '
      # Four significant figures; "-" for null.
      def sig: if . == null then "-" elif . == 0 then 0
        else (. as $x | ($x | fabs | log10 | floor) as $e | pow(10; 3 - $e) as $m | ($x * $m | round) / $m) end;
      "Table 2: counterweights (kg): name min initial max optimised",
      (.balance.counterweights[] | "  \(.name) \(.min_kg) \(.initial_kg) \(.max_kg) \(.optimized_kg | sig)"),
      "Objective: unbalanced \(.balance.objective.unbalanced | sig), optimised \(.balance.objective.optimized | sig), gap \(.balance.objective.gap | sig)",
      "Table 4: RMS on the VS ramp (N, N·mm): component unbalanced balanced reduction %",
      (.rms.vs | to_entries[] | "  \(.key) \(.value.unbalanced | sig) \(.value.balanced | sig) \(.value.reduction_pct | sig)"),
      "Table 5: natural frequencies (Hz): mode modal FRF diff %",
      (.frf.table[] | "  \(.mode) \(.modal_hz | sig) \(.frf_hz | sig) \(.diff_pct | sig)"),
      "Critical speeds (rpm): order mode rpm",
      (.critical_speeds.crossings[] | "  \(.order) \(.mode) \(.rpm | round)")
    ' "$out/result.json"
elif command -v python3 >/dev/null; then
    python3 - "$out/result.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print("Table 2: counterweights (kg): name min initial max optimised")
for c in r["balance"]["counterweights"]:
    print(f"  {c['name']} {c['min_kg']} {c['initial_kg']} {c['max_kg']} {c['optimized_kg']:.4f}")
o = r["balance"]["objective"]
print(f"Objective: unbalanced {o['unbalanced']}, optimised {o['optimized']:.6f}, gap {o['gap']:.2e}")
print("Table 4: RMS on the VS ramp (N, N·mm): component unbalanced balanced reduction %")
for k, v in r["rms"]["vs"].items():
    red = "-" if v["reduction_pct"] is None else f"{v['reduction_pct']:.2f}"
    print(f"  {k} {v['unbalanced']:.4g} {v['balanced']:.4g} {red}")
print("Table 5: natural frequencies (Hz): mode modal FRF diff %")
for t in r["frf"]["table"]:
    print(f"  {t['mode']} {t['modal_hz']:.3f} {t['frf_hz']:.3f} {t['diff_pct']:.3f}")
print("Critical speeds (rpm): order mode rpm")
for c in r["critical_speeds"]["crossings"]:
    print(f"  {c['order']} {c['mode']} {c['rpm']:.0f}")
PY
else
    head -c 2000 "$out/result.json"
    echo
fi

# The plot endpoints list what they offer; save the shaking forces (or the first listed).
plots=$(curl -sS "${auth[@]}" -w '\n%{http_code}' "$url/v1/jobs/$id/plots")
if [ "${plots##*$'\n'}" = 200 ]; then
    list=${plots%$'\n'*}
    plot=$(printf '%s' "$list" | grep -o '"url":"[^"]*forces[^"]*"' | head -n 1 | cut -d'"' -f4)
    [ -n "$plot" ] || plot=$(printf '%s' "$list" | grep -o '"url":"[^"]*"' | head -n 1 | cut -d'"' -f4)
    if [ -n "$plot" ]; then
        name=$(basename "$plot")
        curl -fsS "${auth[@]}" "$url$plot" -o "$out/$name"
        echo "== GET $plot: saved $out/$name"
    else
        echo "== the job lists no plots"
    fi
else
    echo "== GET /v1/jobs/$id/plots: HTTP ${plots##*$'\n'} (this server has no plot endpoints)"
fi
