#!/usr/bin/env python3
"""Whole-process wall and CPU time of `dcr run JOB`, binaries interleaved.

    scripts/wall.py [--runs N] [--job JOB.json] BIN [BIN ...] [-- EXTRA DCR ARGS]

Each run is spawned directly (posix_spawn, stdout to /dev/null) and reaped with wait4, so
the figures hold no shell; the binaries take turns run by run, so a drift of the machine
reaches them alike. Prints per binary the median and 10th percentile of the wall time and
the median CPU time (user + system) in ms. Default job: the preset VS Nelder-Mead balance
job with analyses off.
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--job")
    parser.add_argument("bins", nargs="+")
    argv, extra = sys.argv[1:], []
    if "--" in argv:
        cut = argv.index("--")
        argv, extra = argv[:cut], argv[cut + 1 :]
    args = parser.parse_args(argv)
    job = args.job
    if job is None:
        fd, job = tempfile.mkstemp(suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump({"preset": "paper", "analysis": False}, f)
    devnull = os.open(os.devnull, os.O_WRONLY)
    wall = {b: [] for b in args.bins}
    cpu = {b: [] for b in args.bins}
    for _ in range(args.runs):
        for b in args.bins:
            start = time.perf_counter()
            pid = os.posix_spawn(
                b,
                [b, *extra, "run", job],
                os.environ,
                file_actions=[(os.POSIX_SPAWN_DUP2, devnull, 1)],
            )
            _, status, usage = os.wait4(pid, 0)
            wall[b].append((time.perf_counter() - start) * 1e3)
            if os.waitstatus_to_exitcode(status) != 0:
                raise SystemExit(f"{b} run {job} failed")
            cpu[b].append((usage.ru_utime + usage.ru_stime) * 1e3)
    for b in args.bins:
        w = sorted(wall[b])
        print(
            f"{b}: wall median {statistics.median(w):.2f} ms, p10 {w[len(w) // 10]:.2f} ms;"
            f" CPU median {statistics.median(cpu[b]):.2f} ms ({args.runs} runs)"
        )


if __name__ == "__main__":
    main()
