"""Schemathesis hooks for scripts/schemathesis.sh (loaded through SCHEMATHESIS_HOOKS).

positive_data_acceptance sends bodies that satisfy the OpenAPI schema and expects them
accepted. The schema states every rule on a single field; the rules between fields
cannot be stated in it, and scripts/schemathesis.sh lists them, each with its reason, in
DCR_ST_CROSS_FIELD_RULES. A positive job document that breaks only such rules is left
out here, as the server itself classifies it: POST /v1/validate names the rule of every
violation. A document rejected for anything else stays in, and fails the check.
"""

import atexit
import collections
import itertools
import json
import os
import urllib.error
import urllib.request

import schemathesis

ALLOWED = {rule for rule in os.environ["DCR_ST_CROSS_FIELD_RULES"].split(",") if rule}
BASE_URL = os.environ["DCR_ST_BASE_URL"]


LEFT_OUT = collections.Counter()


@atexit.register
def report():
    total = sum(LEFT_OUT.values())
    rules = ", ".join(f"{rule} {n}" for rule, n in LEFT_OUT.most_common())
    print(f"schemathesis hooks: {total} positive documents left out for listed rules ({rules})")


def breaks_only_listed_rules(body):
    """Whether the server rejects `body` for listed cross-field rules only."""
    if not isinstance(body, dict):
        return False
    request = urllib.request.Request(
        f"{BASE_URL}/v1/validate",
        data=json.dumps(body).encode(),
        headers={"content-type": "application/json"},
        method="POST",
    )
    try:
        with urllib.request.urlopen(request, timeout=30):
            return False
    except urllib.error.HTTPError as e:
        if e.code != 422:
            return False
        errors = json.load(e).get("errors", [])
        listed = bool(errors) and all(err.get("rule") in ALLOWED for err in errors)
        if listed:
            LEFT_OUT.update({err["rule"] for err in errors})
        return listed


def positive(case):
    return case.meta is not None and case.meta.generation.mode.is_positive


def keep(case):
    return not positive(case) or not breaks_only_listed_rules(case.body)


@schemathesis.hook("map_case").apply_to(method="POST", path="/v1/jobs")
def a_key_of_its_own(ctx, case):
    """A key is bound to the first body posted with it; a positive case reusing another
    case's key with a different body would rightly get 422. Each gets its own."""
    headers = case.headers or {}
    if positive(case) and "Idempotency-Key" in headers:
        key = f"{next(KEYS)}-{headers['Idempotency-Key']}"[:255]
        case.headers = {**headers, "Idempotency-Key": key}
    return case


KEYS = itertools.count()

for path in ("/v1/jobs", "/v1/validate"):

    @schemathesis.hook("filter_case").apply_to(method="POST", path=path)
    def documents_within_the_schemas_reach(ctx, case):
        return keep(case)

    @schemathesis.hook("before_add_examples").apply_to(method="POST", path=path)
    def examples_within_the_schemas_reach(ctx, examples):
        examples[:] = [case for case in examples if not breaks_only_listed_rules(case.body)]
