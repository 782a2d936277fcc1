#!/usr/bin/env bash
# Runs schemathesis (pinned) with every check against a fresh `dcr serve` and the committed
# OpenAPI document. positive_data_acceptance is excluded: the job document has rules JSON
# Schema cannot state (a Grashof linkage, min ≤ initial ≤ max, sample caps), so data that
# is schema-valid may still, correctly, get 422.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check "schemathesis==4.32.5"
dir=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/release/dcr serve --bind "127.0.0.1:$port" --database "sqlite://$dir/st.sqlite" --workers 2 >"$dir/serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null; rm -rf "$dir"' EXIT
for _ in $(seq 100); do curl -fs "http://127.0.0.1:$port/healthz" >/dev/null && break; sleep 0.1; done
st run openapi/openapi.json --url "http://127.0.0.1:$port" --checks all \
    --exclude-checks positive_data_acceptance --mode all -n 50 --seed 1 --no-color
