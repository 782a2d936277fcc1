#!/usr/bin/env bash
# Runs schemathesis (pinned) with every check, positive_data_acceptance included, against a
# fresh `dcr serve` and the committed OpenAPI document.
#
# Every rule on a single field is in the schema. The rules between fields are not, and a
# schema-valid job document that breaks one of them is rightly answered 422. These are
# the rules scripts/schemathesis_hooks.py lets the server reject, each with why the
# schema does not state it (the names are the `rule` of a 422's errors[]):
rules=(
    grashof                   # crank + any link < the other two: a sum of fields
    coupler_joint_on_rocker   # rocker_joint_mm <= rocker_mm: two fields
    counterweight_on_rocker   # radius_mm <= mechanism.rocker_mm when link is rocker: across objects
    bounds_order              # min <= initial <= max: three fields
    placement_bounds_paired   # radius_min_mm with radius_max_mm, angle_min_deg with angle_max_deg: an if/then
    angle_span                # angle_max_deg - angle_min_deg <= 360: two fields
    unique_names              # counterweight names differ: across array items
    weights_not_both_zero     # force_weight + moment_weight > 0: a sum of fields
    sample_cap                # the profiles' total samples <= the cap: durations times the rate
    profile_samples           # duration x sample_rate_hz >= 2 samples: a product of fields
    interval_order            # f_max_hz > f_min_hz, rpm_range[1] > rpm_range[0]: two fields
    steady_window             # steady_window_s <= the response profile's duration: a sum of fields
    mass_matrix               # the inertia tensor is positive definite: a property of six fields
    mounts_hold_block         # the mounts' stiffness leaves no rigid-body mode: a property of all mounts
    result_size_cap           # the estimated result <= the server's cap: points, FRF grid, compare together
    memory_budget             # the estimated memory <= the server's budget: samples times counterweights and more
    counterweights_required   # kind balance needs a counterweight: an if/then, which generated
                              # clients cannot model (openapi-python-client drops the typed model)
    mounts_design_required    # kind mounts needs mounts_design: the same if/then
    design_pointer            # a pointer's mount index exists: across the document
    design_range              # a variable's bounds within its field's range: the range depends on the pointer
    duplicate_pointer         # a field is set once: across array items
    tie_to_self               # a tie is not its variable's own pointer: two fields
    tie_cycle                 # ties do not lead back to their variable: across array items
    tie_units                 # a tie joins fields of one unit: two pointers
    terms_required            # the objective has at least one term: optional fields together
    window_target             # a window names exactly one of dof and mode: two optional fields
    ascending                 # measured frequencies ascend: across array items
)
# And one rule of state, not of any document: an Idempotency-Key answers for the body it
# first came with, and the same key with another body is 422 (IETF idempotency-key draft).
# The hooks give every positive POST /v1/jobs its own key.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check "schemathesis==4.32.5"
dir=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/release/dcr serve --bind "127.0.0.1:$port" --database "sqlite://$dir/st.sqlite" --workers 2 >"$dir/serve.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null; rm -rf "$dir"' EXIT
for _ in $(seq 100); do curl -fs "http://127.0.0.1:$port/healthz" >/dev/null && break; sleep 0.1; done
export DCR_ST_BASE_URL="http://127.0.0.1:$port"
export DCR_ST_CROSS_FIELD_RULES
DCR_ST_CROSS_FIELD_RULES=$(IFS=,; echo "${rules[*]}")
export SCHEMATHESIS_HOOKS=scripts.schemathesis_hooks
st run openapi/openapi.json --url "http://127.0.0.1:$port" --checks all \
    --mode all -n 50 --seed 1 --no-color
