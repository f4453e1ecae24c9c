"""Work in a forked second process (:func:`in_child`): the long tables' writers and the simulator's, where
formatting text holds the GIL and a thread would not help, and a long reference read (and its markers fitted)
while the devices are read (:func:`imubench.pipeline.loading.load_session`).
"""

from __future__ import annotations

import copyreg
import io
import os
import pickle
from collections.abc import Callable
from types import MappingProxyType
from typing import TypeVar

from imubench.core.errors import ImubenchError

#: Rows from which a table is written by two processes (below, a process costs more than it saves).
PARALLEL_ROWS = 200_000

T = TypeVar("T")


def worth_forking(rows: int) -> bool:
    """Whether writing ``rows`` rows is worth a second process (:func:`in_child`), and one can be forked here."""
    return rows >= PARALLEL_ROWS and can_fork()


def can_fork() -> bool:
    """Whether :func:`in_child` may fork here: the platform forks, and this process runs no other Python
    thread (a fork copies only the calling thread, and a lock another one holds would stay held in the child)."""
    import multiprocessing
    import threading

    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


#: Files from which a reading is worth a second process (:func:`ahead`): 35 s of a 200 Hz Vicon CSV, 6 s of a WB-3
#: CAN log; below, a process saves little.
PARALLEL_BYTES = 1_000_000


def ahead(job: Callable[[], T], path: str | os.PathLike[str], *, what: str, alone: bool = True) -> Callable[[], T]:
    """Start ``job()``, which reads ``path``, and return what gives its result: in a forked process
    (:func:`in_child`) where the file is long (:data:`PARALLEL_BYTES`), ``alone`` (nothing else here reads it: it
    would be read twice) and a process can be forked, so that this one can work meanwhile; else here and now
    (its error raised here and now)."""
    try:
        long = os.path.isfile(path) and os.path.getsize(path) >= PARALLEL_BYTES
    except OSError:
        long = False
    if long and alone and can_fork():
        return in_child(job, what=what)
    result = job()
    return lambda: result


def in_child(job: Callable[[], T], *, what: str) -> Callable[[], T]:
    """Start ``job()`` in a forked process and return what waits for it and gives its result (pickled back:
    the series' read-only mappings travel as mappings), or raises its error here (an
    :class:`ImubenchError` as it was, anything else as one naming ``what``). Formatting text holds the GIL,
    so a thread would not help; the child shares the parent's arrays (copy on write) and leaves by
    ``os._exit``, flushing nothing of the parent's."""
    import multiprocessing

    receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (its work and its errors are checked in the parent)
        code = 0
        try:
            send.send_bytes(_dumps((True, job())))
        except BaseException as err:  # noqa: BLE001 - everything goes back to the parent
            send.send_bytes(_dumps((False, err if isinstance(err, ImubenchError) else ImubenchError(f"{what}: {type(err).__name__}: {err}"))))
            code = 1
        finally:
            os._exit(code)
    send.close()

    def wait() -> T:
        try:
            done, value = pickle.loads(receive.recv_bytes())
        except EOFError:
            done, value = False, ImubenchError(f"{what}: the process ended without a word")
        finally:
            receive.close()
        _, status = os.waitpid(pid, 0)
        if not done:
            raise value
        if status != 0:
            raise ImubenchError(f"{what}: the process failed (status {status})")
        return value

    return wait


def _dumps(value: object) -> bytes:
    """``value`` pickled, with read-only mappings (which pickle refuses) as mappings made read-only again."""
    out = io.BytesIO()
    pickler = pickle.Pickler(out, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = {**copyreg.dispatch_table, MappingProxyType: lambda m: (_mapping_proxy, (dict(m),))}
    pickler.dump(value)
    return out.getvalue()


def _mapping_proxy(mapping: dict) -> MappingProxyType:
    return MappingProxyType(mapping)
