"""The one local process pool of sloshsim (regime maps, frequency sweeps).

A pool of the standard library's ``spawn`` context re-imports the parent's
``__main__`` in every worker: a user's plain script without an
``if __name__ == "__main__":`` guard then starts the pool again in each worker
and dies with ``BrokenProcessPool``.  joblib's loky executor starts workers
that do not run ``__main__`` (the tasks are pickled with cloudpickle instead),
so the same pool serves a plain script, an interactive session and a notebook
unchanged; it does not fork a process that may hold threads either.  The
executor is reused from one call to the next (its workers stay for
:data:`IDLE_TIMEOUT` seconds), which saves the workers' start-up of numpy,
scipy and sloshsim at every call.

A user's own :class:`concurrent.futures.Executor` (a Dask client's, a pool of
their own) is used as given instead.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from typing import TypeVar

__all__ = ["IDLE_TIMEOUT", "check_executor", "local_executor", "run_tasks"]

T = TypeVar("T")

#: Seconds an idle worker of the local pool waits for more work before it exits.
IDLE_TIMEOUT = 60


def local_executor(workers: int) -> Executor:
    """The local process pool with ``workers`` processes (loky's reusable executor).

    Parameters
    ----------
    workers : int
        Processes (>= 1); the pool is resized when a call asks for another number.

    Returns
    -------
    concurrent.futures.Executor
    """
    from joblib.externals.loky import get_reusable_executor

    executor: Executor = get_reusable_executor(max_workers=int(workers), timeout=IDLE_TIMEOUT)
    return executor


def check_executor(executor: object) -> Executor:
    """``executor`` if it can run tasks (has ``submit``), else a ValueError naming it."""
    if not callable(getattr(executor, "submit", None)):
        raise ValueError(f"executor must be a concurrent.futures.Executor (got {type(executor).__name__})")
    return executor  # type: ignore[return-value]


def run_tasks(
    tasks: Sequence[Callable[[], T]],
    *,
    workers: int = 1,
    executor: Executor | None = None,
    order: Sequence[int] | None = None,
) -> list[T]:
    """Run every task and return their results in the tasks' order.

    Parameters
    ----------
    tasks : sequence of callables without arguments
        Each must pickle (a :func:`functools.partial` of a module-level function).
    workers : int
        Processes of the local pool; with 1 (or a single task) and no
        ``executor`` the tasks run here, one after the other.
    executor : concurrent.futures.Executor, optional
        Runs the tasks instead of the local pool (e.g. a Dask client's executor).
    order : sequence of int, optional
        The order in which the tasks are handed out (a permutation of their
        indices; default: as given), e.g. the longest first.

    Returns
    -------
    list
        ``[task() for task in tasks]``, wherever they ran.  If one fails, the
        tasks not yet started are cancelled and its exception is raised; on an
        interrupt (Ctrl-C) the local pool's workers are stopped as well.
    """
    sequence = list(range(len(tasks))) if order is None else [int(k) for k in order]
    if sorted(sequence) != list(range(len(tasks))):
        raise ValueError(f"order must be a permutation of the {len(tasks)} task indices (got {list(order or [])!r})")
    if executor is None and (workers <= 1 or len(tasks) <= 1):
        return [task() for task in tasks]
    local = executor is None
    if executor is None:
        executor = local_executor(min(workers, len(tasks), os.cpu_count() or 1))
    futures: dict[int, Future[T]] = {k: executor.submit(tasks[k]) for k in sequence}
    try:
        return [futures[k].result() for k in range(len(tasks))]
    except BaseException as exc:
        for future in futures.values():  # do not finish work nobody will see
            future.cancel()
        if local and not isinstance(exc, Exception):
            # Interrupted (Ctrl-C): the running tasks would keep the reused workers busy and the
            # next call would wait for them; stop those workers (the next call starts new ones).
            executor.shutdown(wait=False, kill_workers=True)  # type: ignore[call-arg]
        raise
