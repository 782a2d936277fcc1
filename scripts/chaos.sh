#!/usr/bin/env bash
# A bounded soak (under 3 minutes, loopback only): two `dcr serve` nodes on a fresh
# PostgreSQL schema reached through a TCP proxy the script controls, under load with idle and
# trickling connections, a `kill -9` of one node, a database partition and a refusal.
# Prints jobs accepted / succeeded / lost / duplicated and the worst /healthz latency; exits
# non-zero when a job was lost or duplicated.
#
#   scripts/chaos.sh            (CHAOS_SOAK_S=90 by default: the load phase, in seconds)
#
# Environment: DCR_PG_URL (default postgres://postgres@127.0.0.1:5432/test).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
    sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
fi
pg="${DCR_PG_URL:-postgres://postgres@127.0.0.1:5432/test}"
cargo build --release --quiet --bin dcr
schema="dcr_chaos_$(date +%s)_$$"
psql "$pg" -qc "CREATE SCHEMA $schema"
trap 'psql "$pg" -qc "DROP SCHEMA IF EXISTS $schema CASCADE" 2>/dev/null || true' EXIT
sep='?'; [[ "$pg" == *\?* ]] && sep='&'
url="$pg${sep}options=-c%20search_path%3D$schema"
timeout 180 python3 scripts/chaos.py target/release/dcr "$pg" "$url"
