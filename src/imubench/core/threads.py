"""Independent jobs at once, a thread each (pure Python): numpy lets go of the GIL in its array work, so the fits
and scores of two devices, or the blocks of frames of a marker fit, share the cores. Each job is its own (no job
reads what another writes), so the results are the bits of one job after the other.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")

_worker = threading.local()

#: Reference samples up to which the devices run a thread each (:func:`worth_threads`): 20 minutes at 200 Hz. Beyond, two
#: devices' temporaries at once cost more memory than the time is worth (bench/hour.py: an hour's score peaked at
#: 1308 MB with the devices in threads, against 957 MB one after the other).
THREAD_SAMPLES = 240_000


def worth_threads(samples: int) -> bool:
    """Whether devices scored on ``samples`` reference samples may run a thread each (:data:`THREAD_SAMPLES`)."""
    return samples <= THREAD_SAMPLES


def in_threads(jobs: Sequence[Callable[[], T]], *, enabled: bool = True) -> list[T]:
    """Each of ``jobs`` called, a thread per core, and their results in order; the first job's error (in that order)
    is raised, as one after the other would raise it. One after the other, here, where ``enabled`` is False, there
    is one core or one job, or this runs inside such a thread already (no pool within a pool).

    >>> in_threads([lambda: 1, lambda: 2])
    [1, 2]
    """
    workers = min(len(jobs), os.cpu_count() or 1)
    if not enabled or workers <= 1 or getattr(_worker, "busy", False):
        return [job() for job in jobs]

    def run(job: Callable[[], T]) -> T:
        _worker.busy = True
        try:
            return job()
        finally:
            _worker.busy = False

    with ThreadPoolExecutor(workers, thread_name_prefix="imubench-jobs") as pool:
        futures = [pool.submit(run, job) for job in jobs]
        return [f.result() for f in futures]
