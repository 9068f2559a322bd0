# SPDX-License-Identifier: Apache-2.0
"""What the Python peers of bench/latency_vs_baselines share: the command line, the timing rule, peak RSS and
the JSON report. Every peer must time the same way, so the rule lives here once (README.md beside this file)."""
from __future__ import annotations

import argparse
import ctypes
import json
import pathlib
import resource
import statistics
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools"))  # the PyTorch reference model, rarm_ref

WARMUPS = 2
# Warm-up lasts at least this long too: a process's first tens of milliseconds can run several times
# slower (its threads not yet spread over the cores), and a 2 ms call would finish its 2 warm-ups inside them.
WARMUP_SECONDS = 0.3
REPORT_KEYS = ("runtime", "version", "model", "threads", "runs", "refs", "encoder_ms",
               "encoder_batch8_ms_per_frame", "step_ms", "peak_rss_mb", "notes")


def parse_refs(text: str) -> list[int]:
    refs = [int(part) for part in text.split(",") if part.strip()]
    if not refs or min(refs) < 1:
        raise argparse.ArgumentTypeError(f"--refs needs positive integers, got {text!r}")
    return refs


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def peer_arguments(description: str) -> argparse.ArgumentParser:
    """The options every peer takes; a script adds its own."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--threads", type=positive_int, default=1, help="intra-op threads (default 1)")
    parser.add_argument("--refs", type=parse_refs, default=parse_refs("64,128,256"),
                        help="reference clip counts M for step_ms, comma-separated (default 64,128,256)")
    parser.add_argument("--runs", type=positive_int, default=10,
                        help=f"timed repetitions after {WARMUPS} warm-ups (and {WARMUP_SECONDS} s at least); the median is "
                             "reported (default 10)")
    parser.add_argument("--json", required=True, type=pathlib.Path, help="where to write the JSON report")
    return parser


MALLOC_NOTE = "glibc malloc keeps freed memory (peer_common.keep_freed_memory)"


def keep_freed_memory() -> None:
    """Stops glibc malloc from returning freed memory to the kernel and from mmap-ing large blocks.

    Eager PyTorch frees and reallocates its intermediate tensors on every call. With glibc's defaults a tensor
    of more than a few MB comes back as fresh pages each time, and first-touch page faults are slow on the
    build VM (about 15 µs per 4 KiB page): rarm-tiny's M=256 step took 195 ms with the defaults and 32 ms
    without the faults, so the defaults would time the kernel rather than the runtime.
    """
    libc = ctypes.CDLL("libc.so.6")
    m_trim_threshold, m_mmap_threshold = -1, -3  # <malloc.h>
    for option in (m_trim_threshold, m_mmap_threshold):
        if libc.mallopt(option, 2 ** 31 - 1) != 1:
            raise OSError(f"mallopt({option}) failed")


def configure_torch(threads: int) -> None:
    """Call first, before the model is loaded."""
    keep_freed_memory()
    import torch
    torch.set_num_threads(threads)


def median_ms(fn, runs: int) -> float:
    """Median wall-clock milliseconds of `runs` calls of fn() after at least WARMUPS untimed calls and
    WARMUP_SECONDS."""
    start, calls = time.perf_counter(), 0
    while calls < WARMUPS or time.perf_counter() - start < WARMUP_SECONDS:
        fn()
        calls += 1
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def peak_rss_mb() -> float:
    """Peak resident set of this process so far (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def summary_line(report: dict) -> str:
    def ms(value):
        return "n/a" if value is None else f"{value:.2f}"
    steps = ", ".join(f"M={m} {ms(v)}" if m != "-" else ms(v) for m, v in report["step_ms"].items())
    return (f"{report['runtime']} ({report['model']}, {report['threads']} threads, {report['runs']} runs): "
            f"encoder {ms(report['encoder_ms'])} ms, batch8 {ms(report['encoder_batch8_ms_per_frame'])} ms/frame, "
            f"step {steps} ms, peak RSS {report['peak_rss_mb']:.0f} MB")


def write_report(path: pathlib.Path, report: dict) -> None:
    """Writes the report as one JSON object and prints its one-line summary."""
    missing = [key for key in REPORT_KEYS if key not in report]
    if missing:
        raise KeyError(f"report lacks {missing}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2) + "\n")
    print(summary_line(report))
