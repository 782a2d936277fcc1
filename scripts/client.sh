#!/usr/bin/env bash
# A client nobody here wrote: generates a Python client from openapi/openapi.json with a
# pinned openapi-python-client, failing on any warning about the schema, and drives a
# fresh `target/release/dcr serve` with it (scripts/client_check.py): submit the preset,
# read two events, wait, read typed result fields, fetch a plot as SVG, get the document.
#
#   cargo build --release --bin dcr && scripts/client.sh
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/client-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "openapi-python-client==0.29.1"
out=target/client
rm -rf "$out"
mkdir -p "$out"
"$venv/bin/openapi-python-client" generate --path openapi/openapi.json \
    --output-path "$out/dcr_client" --overwrite --meta none \
    --config openapi/client-config.yaml --fail-on-warning

dir=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/release/dcr serve --bind "127.0.0.1:$port" --database "sqlite://$dir/client.sqlite" \
    --workers 2 >"$dir/serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null; rm -rf "$dir"' EXIT
for _ in $(seq 100); do curl -fs "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
PYTHONPATH="$out" "$venv/bin/python" scripts/client_check.py "http://127.0.0.1:$port" || {
    echo "client check failed; the server's log:" >&2
    tail -n 30 "$dir/serve.log" >&2
    exit 1
}
