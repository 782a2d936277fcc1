#!/usr/bin/env bash
# Browser end-to-end test of the portal page: Debian's chromium, driven by playwright-core
# (e2e/), against a fresh `target/release/dcr serve` on a free port with a temporary SQLite
# database. Installs chromium with apt-get when it is missing (no browser downloads).
# Screenshots land in target/e2e/. Exits non-zero when the test fails.
#
#   cargo build --release --bin dcr && scripts/e2e.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

if [ ! -x /usr/bin/chromium ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y --no-install-recommends chromium ||
        { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends chromium; }
fi

(cd e2e && npm ci --no-audit --no-fund --loglevel=error)

dir=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/release/dcr serve --bind "127.0.0.1:$port" --database "sqlite://$dir/e2e.sqlite" \
    --workers 2 >"$dir/serve.log" 2>&1 &
server=$!
cleanup() {
    kill "$server" 2>/dev/null || true
    wait "$server" 2>/dev/null || true
    rm -rf "$dir"
}
trap cleanup EXIT

ready=""
for _ in $(seq 150); do
    if curl -fs "http://127.0.0.1:$port/readyz" >/dev/null; then ready=yes; break; fi
    kill -0 "$server" 2>/dev/null || break
    sleep 0.1
done
if [ -z "$ready" ]; then
    echo "e2e: dcr serve did not become ready; its log:" >&2
    cat "$dir/serve.log" >&2
    exit 1
fi

mkdir -p target/e2e
status=0
(cd e2e && DCR_URL="http://127.0.0.1:$port" DCR_E2E_ARTIFACTS="$root/target/e2e" \
    timeout 300 node --test --test-reporter=spec portal.test.mjs) || status=$?
if [ "$status" -ne 0 ]; then
    echo "e2e: failed (exit $status); the server's log:" >&2
    tail -n 50 "$dir/serve.log" >&2
fi
exit "$status"
