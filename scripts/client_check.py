"""Drives a live `dcr serve` with a client generated from openapi/openapi.json by
openapi-python-client (scripts/client.sh): every value below is read as a typed
attribute of a generated model, never from a dict.

    PYTHONPATH=target/client python3 scripts/client_check.py http://127.0.0.1:PORT
"""

import sys
import time

from dcr_client import Client
from dcr_client.api.jobs import events, get_document, get_job, get_result, submit
from dcr_client.api.plots import get_plot
from dcr_client.models import (
    JobDocument,
    JobRecord,
    PlotName,
    PresetJobDocument,
    PresetJobDocumentPreset,
    ResultDocument,
    Status,
)
from dcr_client.types import File


def check(condition, what):
    if not condition:
        sys.exit(f"client check failed: {what}")


def main(base_url):
    client = Client(base_url=base_url, raise_on_unexpected_status=True, timeout=60.0)
    record = submit.sync(client=client, body=PresetJobDocument(preset=PresetJobDocumentPreset.PAPER))
    check(isinstance(record, JobRecord), f"POST /v1/jobs gave {record!r}")
    job = record.id

    # The event stream of a job just submitted: its state now, then progress and the
    # final status. The call returns when the stream ends, once the job has finished.
    response = events.sync_detailed(job, client=client)
    check(response.status_code == 200, f"GET /events answered {response.status_code}")
    stream = response.content.decode()
    names = [line[len("event:"):].strip() for line in stream.splitlines() if line.startswith("event:")]
    check(len(names) >= 2, f"at least two events, got {names}")
    check(names[-1] == "status", f"the last event is the final status, got {names}")

    deadline = time.monotonic() + 60
    while True:
        record = get_job.sync(job, client=client, wait_s=10.0)
        check(isinstance(record, JobRecord), f"GET /v1/jobs/{job} gave {record!r}")
        if record.status in (Status.SUCCEEDED, Status.FAILED, Status.CANCELLED):
            break
        check(time.monotonic() < deadline, "the job finished within 60 s")
    check(record.status == Status.SUCCEEDED, f"the job succeeded: {record!r}")

    result = get_result.sync(job, client=client)
    check(isinstance(result, ResultDocument), f"GET /result gave {type(result)}")
    reduction = result.rms.vs.f.reduction_pct
    frequency = result.modal.modes[0].frequency_hz
    check(isinstance(reduction, float), f"rms.vs.F.reduction_pct is a number: {reduction!r}")
    check(isinstance(frequency, float) and frequency > 0, f"modal.modes[0].frequency_hz: {frequency!r}")
    print(f"rms.vs.F.reduction_pct = {reduction:.4f} %, modal.modes[0].frequency_hz = {frequency:.4f} Hz")

    plot = get_plot.sync(job, PlotName.FORCES, client=client)
    check(isinstance(plot, File), f"the plot is a file: {type(plot)}")
    svg = plot.payload.read()
    check(b"<svg" in svg[:200], "the plot is an SVG document")

    document = get_document.sync(job, client=client)
    check(isinstance(document, JobDocument), f"GET /document gave {type(document)}")
    check(document.balance.max_iters == 2000, "the canonical document states the default budget")
    check(all(isinstance(c.mass_kg, float) for c in document.counterweights), "every mass is resolved")
    print(f"typed client: {len(names)} events, {len(svg)} bytes of SVG, document of kind {document.kind.value}")


if __name__ == "__main__":
    main(sys.argv[1])
