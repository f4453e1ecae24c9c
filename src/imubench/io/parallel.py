"""Work in a forked second process (:func:`in_child`): the long tables' writers and the simulator's, where
formatting text holds the GIL and a thread would not help.
"""

from __future__ import annotations

import os
from collections.abc import Callable


from imubench.core.errors import ImubenchError


#: Rows from which a table is written by two processes (below, a process costs more than it saves).
PARALLEL_ROWS = 200_000


def worth_forking(rows: int) -> bool:
    """Whether writing ``rows`` rows is worth a second process (:func:`in_child`), and one can be forked here."""
    return rows >= PARALLEL_ROWS and can_fork()


def can_fork() -> bool:
    """Whether :func:`in_child` may fork here: the platform forks, and this process runs no other Python
    thread (a fork copies only the calling thread, and a lock another one holds would stay held in the child)."""
    import multiprocessing
    import threading

    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def in_child(job: Callable[[], None], *, what: str) -> Callable[[], None]:
    """Start ``job()`` in a forked process and return what waits for it and raises its error here (an
    :class:`ImubenchError` as it was, anything else as one naming ``what``). Formatting text holds the GIL,
    so a thread would not help; the child shares the parent's arrays (copy on write) and leaves by
    ``os._exit``, flushing nothing of the parent's."""
    import multiprocessing

    receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (its work and its errors are checked in the parent)
        code = 0
        try:
            job()
            send.send(None)
        except BaseException as err:  # noqa: BLE001 - everything goes back to the parent
            send.send(err if isinstance(err, ImubenchError) else ImubenchError(f"{what}: {type(err).__name__}: {err}"))
            code = 1
        finally:
            os._exit(code)
    send.close()

    def wait() -> None:
        try:
            error = receive.recv()
        except EOFError:
            error = ImubenchError(f"{what}: the process ended without a word")
        finally:
            receive.close()
        _, status = os.waitpid(pid, 0)
        if error is not None:
            raise error
        if status != 0:
            raise ImubenchError(f"{what}: the process failed (status {status})")

    return wait
