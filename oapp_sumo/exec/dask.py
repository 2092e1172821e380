"""The pool's twin on a Dask distributed cluster: one task per argument, each in a fresh
process on its worker, with the same results (:class:`~oapp_sumo.exec.pool.TaskResult`).

Every task runs through :mod:`oapp_sumo.exec.pool` on the worker, so the timeout, the crash
report and the fresh process per task are those of the local pool. ``shared`` is sent to every
worker once (``scatter(broadcast=True)``), not once per task. dask is imported only when used
(``pip install 'dask[distributed]'``).
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import replace
from typing import Any

from oapp_sumo.exec.pool import _NO_SHARED, Progress, TaskResult, _one_line, _Pool, with_progress


def connect(address: str, timeout: str = "10s") -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address``.

    Raises ImportError without dask.distributed, OSError/TimeoutError/ValueError if the
    scheduler cannot be reached.
    """
    from dask.distributed import Client

    return Client(address, timeout=timeout, set_as_default=False)


def _on_worker(
    fn: Callable[..., Any],
    index: int,
    arg: Any,
    has_shared: bool,
    shared: Any,
    timeout_s: float | None,
    env: Mapping[str, str] | None,
) -> TaskResult:
    pool = _Pool(fn, shared if has_shared else _NO_SHARED, timeout_s, env)
    res = pool.run_in_child(index, arg)
    return replace(res, arg=None)


def run_tasks(
    fn: Callable[..., Any],
    args: Iterable[Any],
    *,
    client: Any,
    timeout_s: float | None = None,
    env: Mapping[str, str] | None = None,
    shared: Any = _NO_SHARED,
    progress: Progress | None = None,
) -> Iterator[TaskResult]:
    """:func:`oapp_sumo.exec.pool.run_tasks` on ``client`` (a Client, or a scheduler address).

    Results come as the tasks finish; a task that could not run (its worker died) has the
    error ``dask: <exception>``. Leaving the loop early cancels the tasks not yet done.
    """
    tasks = list(args)
    return with_progress(_run(fn, tasks, client, timeout_s, env, shared), len(tasks), progress)


def _run(
    fn: Callable[..., Any],
    tasks: list[Any],
    client: Any,
    timeout_s: float | None,
    env: Mapping[str, str] | None,
    shared: Any,
) -> Iterator[TaskResult]:
    if not tasks:
        return
    from dask.distributed import as_completed

    own = isinstance(client, str)
    if own:
        client = connect(client)
    futures: dict[str, tuple[int, Any]] = {}
    try:
        has_shared, data = shared is not _NO_SHARED, None
        if has_shared:
            (data,) = client.scatter([shared], broadcast=True, hash=False)
        token = uuid.uuid4().hex[:8]
        submitted = []
        for i, arg in enumerate(tasks):
            key = f"oapp-task-{getattr(fn, '__name__', 'fn')}-{i}-{token}"
            fut = client.submit(
                _on_worker, fn, i, arg, has_shared, data, timeout_s, env, pure=False, key=key
            )
            futures[fut.key] = (i, arg)
            submitted.append(fut)
        pending = set(futures)
        try:
            for fut in as_completed(submitted, loop=client.loop):
                i, arg = futures[fut.key]
                pending.discard(fut.key)
                try:
                    res = replace(fut.result(), arg=arg)
                except Exception as exc:  # the worker died, or the task could not run
                    res = TaskResult(i, arg, error=f"dask: {_one_line(exc)}")
                yield res
        finally:
            left = [f for f in submitted if f.key in pending]
            if left:
                client.cancel(left)
    finally:
        if own:
            client.close()
