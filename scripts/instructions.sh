#!/usr/bin/env bash
# Instructions a whole `dcr run` executes, counted by valgrind's callgrind: unlike wall or
# CPU time on a shared machine (±10 % between minutes here), the count is the same on every
# run, so a change of a few percent shows. Kernel time (page faults, exec) is not counted,
# and valgrind counts a `rep movs`/`rep stos` (glibc's memcpy and memset of large buffers)
# once per byte moved, which overstates bulk copies against arithmetic.
#
#   scripts/instructions.sh [JOB.json] [BIN ...]     (default: the preset VS Nelder–Mead job,
#                                                      analyses off; target/release/dcr)
#   scripts/instructions.sh job.json /tmp/old/dcr target/release/dcr
#
# Prints, per binary, the instruction count and the ten functions with the most (self).
# Needs valgrind (Debian: apt-get install valgrind).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
job=${1:-}
if [ -z "$job" ]; then
    job=$dir/job.json
    echo '{"preset": "paper", "analysis": false}' >"$job"
fi
shift || true
bins=("$@")
[ ${#bins[@]} -gt 0 ] || bins=(target/release/dcr)
for bin in "${bins[@]}"; do
    out=$dir/callgrind.out
    valgrind --tool=callgrind --callgrind-out-file="$out" "$bin" run "$job" >/dev/null 2>"$dir/log"
    total=$(grep -oE 'Collected : [0-9]+' "$dir/log" | grep -oE '[0-9]+')
    printf '%s: %s instructions\n' "$bin" "$total"
    callgrind_annotate --inclusive=no "$out" 2>/dev/null |
        awk '/^-+$/ {n++; next} n >= 5 && NF && !/file:function/ {print "    " $0}' |
        head -10 | cut -c1-140 || true
    rm -f "$out"
done
