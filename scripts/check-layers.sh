#!/usr/bin/env bash
# The direction of the data flow, held by grep: each layer may use only what comes before
# it (input → domain → kernels → pipeline → report → kinds → plots → queue → service), the
# SI kernels use no serde, unit conversion or presentation, and the queue and HTTP layers
# name no job kind (adding a kind touches only its module and the registration).
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
fail() { echo "check-layers: $*" >&2; status=1; }

# grep hits outside comments and unit tests.
code_only() { grep -v "^src/$1/tests/" | grep -vE '^[^:]+:[0-9]+:\s*//'; }

# Layer → crate modules it must not use. Unit tests (src/*/tests/) may use anything.
check() {
    local dir=$1; shift
    for module in "$@"; do
        if hits=$(grep -rnE "(crate|dcr)::$module\b" "src/$dir" --include=*.rs | code_only "$dir"); then
            fail "src/$dir uses $module:"; echo "$hits" >&2
        fi
    done
}
check domain input mechanism balancing vibration mounts pipeline report kinds plots queue service units
check mechanism input mounts pipeline report kinds plots queue service units
check balancing input mounts pipeline report kinds plots queue service units
check vibration input mounts pipeline report kinds plots queue service units
check mounts input pipeline report kinds plots queue service units
check pipeline input report kinds plots queue service
check report kinds plots queue service
check input pipeline report kinds plots queue service
check kinds plots queue service
check plots kinds queue service
check queue service plots

for kernel in mechanism balancing vibration mounts; do
    if hits=$(grep -rnE "\b(serde|utoipa|axum|tokio|sqlx)\b" "src/$kernel" --include=*.rs | grep -v "^src/$kernel/tests/"); then
        fail "the SI kernel src/$kernel uses serde or service crates:"; echo "$hits" >&2
    fi
done

# The kinds, as the OpenAPI document's JobKind enum lists them.
kinds=$(python3 -c 'import json; print(" ".join(json.load(open("openapi/openapi.json"))["components"]["schemas"]["JobKind"]["enum"]))')
[ -n "$kinds" ] || fail "no job kinds found in openapi/openapi.json"
for kind in $kinds; do
    if hits=$(grep -rniw "$kind" src/queue src/service); then
        fail "the queue or HTTP layer names the kind '$kind':"; echo "$hits" >&2
    fi
done
[ "$status" -eq 0 ] && echo "check-layers: ok (kinds: $kinds)"
exit "$status"
