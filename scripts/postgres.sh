#!/usr/bin/env bash
# Makes sure the PostgreSQL the tests use is running and has the database they name
# (DCR_TEST_DATABASE_URL, default postgres://postgres@127.0.0.1:5432/test): starts the
# local cluster if it is stopped, installs Debian's server package if it is missing.
set -euo pipefail
url="${DCR_TEST_DATABASE_URL:-postgres://postgres@127.0.0.1:5432/test}"
database="${url##*/}"
database="${database%%\?*}"
admin="${url%/*}/postgres"

if ! command -v pg_ctlcluster >/dev/null; then
    echo "postgres.sh: installing PostgreSQL (Debian package postgresql)" >&2
    apt-get install -y -q postgresql >/dev/null || { apt-get update -q && apt-get install -y -q postgresql >/dev/null; }
fi
if ! pg_isready -q -h 127.0.0.1 -p 5432; then
    echo "postgres.sh: starting the local PostgreSQL cluster" >&2
    pg_ctlcluster --skip-systemctl-redirect "$(ls /etc/postgresql | sort -V | tail -1)" main start
    for _ in $(seq 60); do pg_isready -q -h 127.0.0.1 -p 5432 && break; sleep 0.5; done
fi
pg_isready -h 127.0.0.1 -p 5432
if ! psql "$admin" -tAc "SELECT 1 FROM pg_database WHERE datname = '$database'" | grep -q 1; then
    psql "$admin" -c "CREATE DATABASE \"$database\"" >/dev/null
fi
psql "$url" -tAc "SELECT 'postgres.sh: ' || version()"
