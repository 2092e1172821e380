"""Run picklable tasks, each in a fresh Python process, N at a time.

A task is a top-level (importable) callable and one argument: ``fn(arg)``, or
``fn(arg, shared)`` when the call passes ``shared`` (data every task needs). Every task gets a
process of its own (a crash costs only that task, and libraries that hold one state per
process, such as libsumo, start clean). :func:`run_tasks` yields a :class:`TaskResult` per
task as it finishes:

- the return value, or the failure as one line: the exception's text (its traceback kept in
  :attr:`TaskResult.traceback`), ``crashed: signal 11 (SIGSEGV)`` when the process died of a
  signal, ``exited with status N: <last output line>``, or ``timed out after X s`` when it
  ran longer than ``timeout_s`` (the process is then killed);
- on Ctrl-C, SIGTERM, an exception of the caller or a ``break`` out of the loop every child is
  killed before the call returns; a child whose parent died (SIGKILL) ends itself.

Where a child comes from: on Linux, from a caller with one Python thread, it is a fork of
the caller (it keeps the caller's imports, about 0.3 s of a new interpreter's start-up, and
``shared`` is not pickled); elsewhere, with ``OAPP_SUMO_FORK=0``, or once
:func:`no_fork_from_here` has been called (a simulation ran in this process), a new
interpreter. The pool starts and watches its children from the calling thread (no threads of
its own, so that it may fork), ``workers`` at a time.

:func:`run_foreground` runs one task the same way in the foreground: the child shares the
terminal, the SIGTERM/SIGINT the caller gets are passed on to it, and the call waits for it
(``oapp-sumo run``, so that a crash of SUMO costs the run but not the command).

Protocol with a child: the parent writes a pickle file (its ``sys.path``, its main script if
the callable lives there, then the callable and argument) into a temporary folder and starts
``python -c`` on it; the child writes its result, pickled, into the same folder (renamed into
place, so it is complete or absent) and its stdout/stderr go to a log file there (a pool's
child; :func:`run_foreground`'s writes to the terminal). A forked child has the callable and
argument already and writes only its result and log; the callable and argument must still
pickle for the pool (as on a Dask cluster), where whether a child is forked depends on the
caller's threads.
"""

from __future__ import annotations

import contextlib
import faulthandler
import functools
import io
import math
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

_NO_SHARED = object()
_PARENT_POLL_S = 0.2
_POLL_S = 0.005  # how often the pool looks at its children [s]
_TASK, _RESULT, _LOG = "task.pkl", "result.pkl", "output.log"
_CHILD_CODE = (
    "import pickle, sys\n"
    "with open(sys.argv[1] + '/task.pkl', 'rb') as f:\n"
    "    sys.path[:] = pickle.load(f)\n"
    f"from {__name__} import child_main\n"
    "child_main(sys.argv[1], int(sys.argv[2]))\n"
)


def default_workers() -> int:
    """How many tasks run at once by default: the cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class TaskResult:
    """What became of one task.

    Attributes:
        index: the task's position in the ``args`` given.
        arg: the task's argument.
        value: what the callable returned (None if it failed).
        error: None if it succeeded, else one line saying why not.
        traceback: the child's traceback (an exception) or the tail of its output (a crash).
        wall_s: wall time from starting the process to its end [s].
    """

    index: int
    arg: Any
    value: Any = None
    error: str | None = None
    traceback: str | None = None
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


class TaskError(RuntimeError):
    """A task failed (:func:`run_one`); ``result`` holds the details."""

    def __init__(self, result: TaskResult) -> None:
        super().__init__(result.error)
        self.result = result


@dataclass(frozen=True)
class Progress:
    """A tqdm progress bar over the tasks (tqdm's options; ``ok`` says what counts as ok)."""

    desc: str | None = None
    initial: int = 0
    leave: bool = True
    ok: Callable[[TaskResult], bool] | None = None


def with_progress(
    results: Iterable[TaskResult], total: int, progress: Progress | None
) -> Iterator[TaskResult]:
    """Yield ``results`` and advance a bar (runs, ok / failed counts, rate, ETA) after each."""
    if progress is None:
        yield from results
        return
    from tqdm import tqdm

    class Bar(tqdm):  # without tqdm's monitor thread: the pool forks only with one thread
        monitor_interval = 0

    is_ok = progress.ok or (lambda r: r.ok)
    counts = {"ok": 0, "failed": 0}
    with Bar(
        total=progress.initial + total,
        initial=progress.initial,
        unit="run",
        desc=progress.desc,
        leave=progress.leave,
        dynamic_ncols=True,
    ) as bar:
        for res in results:
            yield res
            counts["ok" if is_ok(res) else "failed"] += 1
            bar.set_postfix(ok=counts["ok"], failed=counts["failed"], refresh=False)
            bar.update(1)


def run_tasks(
    fn: Callable[..., Any],
    args: Iterable[Any],
    *,
    workers: int | None = None,
    timeout_s: float | None = None,
    env: Mapping[str, str] | None = None,
    shared: Any = _NO_SHARED,
    progress: Progress | None = None,
) -> Iterator[TaskResult]:
    """Run ``fn(arg)`` for every ``arg``, each in a fresh process, ``workers`` at a time.

    Yields the results as the tasks finish. ``env`` is added to the children's environment.
    Interrupting the loop (Ctrl-C, SIGTERM, ``break``, an exception) kills every child.
    """
    tasks = list(args)
    pool = _Pool(fn, shared, timeout_s, env)
    return with_progress(pool.run(tasks, workers or default_workers()), len(tasks), progress)


def run_one(
    fn: Callable[..., Any],
    arg: Any,
    *,
    timeout_s: float | None = None,
    env: Mapping[str, str] | None = None,
    shared: Any = _NO_SHARED,
) -> Any:
    """``fn(arg)`` in a fresh process: its value, or :class:`TaskError` if it failed."""
    (res,) = run_tasks(fn, [arg], workers=1, timeout_s=timeout_s, env=env, shared=shared)
    if not res.ok:
        raise TaskError(res)
    return res.value


class Background:
    """One task started by :func:`start_in_background`, running while the caller goes on."""

    def __init__(self, pool: _Pool, started: _Child | TaskResult) -> None:
        self._pool, self._started = pool, started

    def done(self) -> bool:
        """Whether the task has ended (without waiting)."""
        s = self._started
        return isinstance(s, TaskResult) or s.proc.poll() is not None

    def result(self) -> TaskResult:
        """Wait for the task (killed past its timeout) and return how it ended."""
        s = self._started
        if isinstance(s, _Child):
            remaining = s.deadline - time.perf_counter()
            with contextlib.suppress(subprocess.TimeoutExpired):
                s.proc.wait(timeout=None if remaining == math.inf else max(remaining, 0.0))
            self._started = s = self._pool._finish(s)
        return s

    def kill(self) -> TaskResult:
        """Kill the task if it still runs; how it ended (a crash by SIGKILL if it ran)."""
        s = self._started
        if isinstance(s, _Child):
            with contextlib.suppress(OSError):
                s.proc.kill()
        return self.result()


def start_in_background(
    fn: Callable[..., Any],
    arg: Any,
    *,
    timeout_s: float | None = None,
    env: Mapping[str, str] | None = None,
) -> Background:
    """Start ``fn(arg)`` in a process of its own, as the pool does, and return at once.

    The caller may go on starting other children (the pool's included: unlike a thread of
    this process, this leaves it single-threaded, so they may still be forks). Call
    :meth:`Background.result` to wait for it, :meth:`Background.kill` to abandon it.
    """
    pool = _Pool(fn, _NO_SHARED, timeout_s, env)
    return Background(pool, pool._start(0, arg))


def run_foreground(
    fn: Callable[..., Any],
    arg: Any,
    *,
    env: Mapping[str, str] | None = None,
    kill_after_s: float | None = None,
    forward: tuple[int, ...] = (signal.SIGTERM, signal.SIGINT),
    grace_s: float = 30.0,
    send_as: int | None = None,
) -> TaskResult:
    """``fn(arg)`` in a process of its own that shares this one's terminal, as if run here
    (a fork of this one where :func:`forks_now`, else a new interpreter).

    The child has its own stdout/stderr (this process's) and its own session, so a terminal's
    Ctrl-C reaches it once, through here: the signals in ``forward`` that this process gets
    (in the main thread) are passed on to the child (as ``send_as`` if given), which is
    expected to handle them and end its work cleanly; a child still running ``grace_s``
    after the first one is killed. After
    ``kill_after_s`` seconds the child is killed (``timed out``). Returns how it ended;
    :attr:`TaskResult.arg` holds the numbers of the signals passed on (a tuple).
    """
    t0 = time.perf_counter()
    forwarded: list[int] = []
    with tempfile.TemporaryDirectory(prefix="oapp-task-") as tmp:
        folder = Path(tmp)
        fork = forks_now()
        if not fork:  # a forked child needs no task file
            try:
                _write_task(folder / _TASK, fn, arg, _NO_SHARED)
            except Exception as exc:
                return _failure(0, (), exc, t0)
        started: list[subprocess.Popen[bytes] | _Forked] = []

        def pass_on(signum: int, frame: Any) -> None:
            forwarded.append(signum)
            for child in started:  # none yet: the child is sent the first signal once it runs
                with contextlib.suppress(OSError):
                    child.send_signal(send_as or signum)

        main = threading.current_thread() is threading.main_thread()
        old = {s: signal.signal(s, pass_on) for s in forward} if main else {}
        try:
            proc: subprocess.Popen[bytes] | _Forked
            if fork:
                proc = _fork(folder, functools.partial(fn, arg), env, forward)
            else:
                proc = subprocess.Popen(
                    [sys.executable, "-c", _CHILD_CODE, tmp, str(os.getpid())],
                    stdin=subprocess.DEVNULL,
                    env={**os.environ, **(env or {})},
                    start_new_session=True,
                )
        except BaseException:
            for s, h in old.items():
                signal.signal(s, h)
            raise
        started.append(proc)
        if forwarded:
            with contextlib.suppress(OSError):
                proc.send_signal(send_as or forwarded[0])
        deadline = math.inf if kill_after_s is None else t0 + kill_after_s
        grace_end = math.inf
        killed: str | None = None
        try:
            while proc.poll() is None:
                now = time.perf_counter()
                if forwarded and grace_end == math.inf:
                    grace_end = now + grace_s
                if now >= deadline:
                    killed = f"timed out after {kill_after_s:g} s"
                elif now >= grace_end:
                    name = _signal_name(forwarded[0])
                    killed = f"killed: still running {grace_s:g} s after {name} was passed on"
                if killed:
                    break
                with contextlib.suppress(subprocess.TimeoutExpired):
                    proc.wait(timeout=0.05)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            for s, h in old.items():
                signal.signal(s, h)
        wall = time.perf_counter() - t0
        if killed:
            return TaskResult(0, tuple(forwarded), error=killed, wall_s=wall)
        return _read_result(folder, 0, tuple(forwarded), proc.returncode, wall)


@dataclass
class _Child:
    """A task's running process, its folder and when it must have ended."""

    index: int
    arg: Any
    proc: subprocess.Popen[bytes] | _Forked
    folder: tempfile.TemporaryDirectory[str]
    t0: float
    deadline: float


class _Pool:
    """Starts one child per task, at most ``workers`` at a time, from the calling thread: a
    fork of this process where :func:`forks_now` (it keeps the imports, and ``shared`` needs
    no pickling), else a new interpreter; then polls them until they end."""

    def __init__(
        self,
        fn: Callable[..., Any],
        shared: Any,
        timeout_s: float | None,
        env: Mapping[str, str] | None,
    ) -> None:
        self.fn = fn
        self.shared = shared
        self.timeout_s = timeout_s
        self.extra_env = dict(env or {})
        self.env = {**os.environ, **self.extra_env}
        self._running: list[_Child] = []

    def run(self, tasks: list[Any], workers: int) -> Iterator[TaskResult]:
        if not tasks:
            return
        todo = list(range(len(tasks)))[::-1]
        with _sigterm_interrupts():
            try:
                while todo or self._running:
                    while todo and len(self._running) < workers:
                        i = todo.pop()
                        started = self._start(i, tasks[i])  # in self._running if it runs
                        if isinstance(started, TaskResult):
                            yield started
                    now = time.perf_counter()
                    ended = [
                        c for c in self._running if c.proc.poll() is not None or now >= c.deadline
                    ]
                    # all finished before the caller gets the first (their wall times)
                    yield from [self._finish(c) for c in ended]
                    if not ended:
                        time.sleep(_POLL_S)
            finally:
                self.cancel()

    def cancel(self) -> None:
        """Kill the running children (all first, then wait for each) and remove their
        folders."""
        for child in self._running:
            with contextlib.suppress(OSError):
                child.proc.kill()
        while self._running:
            child = self._running.pop()
            child.proc.wait()
            child.folder.cleanup()

    def run_in_child(self, index: int, arg: Any) -> TaskResult:
        """One task, waited for here (on a Dask worker: one of its threads)."""
        return Background(self, self._start(index, arg)).result()

    def _start(self, index: int, arg: Any) -> _Child | TaskResult:
        """Start the task's child and add it to the running ones (or say why it could not
        start)."""
        t0 = time.perf_counter()
        tmp = tempfile.TemporaryDirectory(prefix="oapp-task-")
        folder = Path(tmp.name)
        deadline = math.inf if self.timeout_s is None else t0 + self.timeout_s
        children: list[_Child] = []

        def record(proc: subprocess.Popen[bytes] | _Forked) -> None:
            children.append(_Child(index, arg, proc, tmp, t0, deadline))
            self._running.append(children[0])

        try:
            if forks_now():
                fn, shared = self.fn, self.shared
                if shared is _NO_SHARED:
                    call = functools.partial(fn, arg)
                else:
                    call = functools.partial(fn, arg, shared)
                log = folder / _LOG
                _fork(folder, call, self.extra_env, _CHILD_SIGNALS, output=log, started=record)
            else:
                _write_task(folder / _TASK, self.fn, arg, self.shared)
                with open(folder / _LOG, "wb") as out:
                    record(
                        subprocess.Popen(
                            [sys.executable, "-c", _CHILD_CODE, tmp.name, str(os.getpid())],
                            stdin=subprocess.DEVNULL,
                            stdout=out,
                            stderr=subprocess.STDOUT,
                            env=self.env,
                        )
                    )
        except Exception as exc:
            if children:  # started, then failed here: as if it never ran
                self._running.remove(children[0])
                with contextlib.suppress(OSError):
                    children[0].proc.kill()
                children[0].proc.wait()
            tmp.cleanup()
            return _failure(index, arg, exc, t0)
        return children[0]

    def _finish(self, child: _Child) -> TaskResult:
        """The result of a child that ended, or was past its deadline (then killed); it is no
        longer among the running ones."""
        with contextlib.suppress(ValueError):
            self._running.remove(child)
        try:
            if child.proc.poll() is None:
                child.proc.kill()
                child.proc.wait()
                return TaskResult(
                    child.index,
                    child.arg,
                    error=f"timed out after {self.timeout_s:g} s",
                    wall_s=time.perf_counter() - child.t0,
                )
            wall = time.perf_counter() - child.t0
            code = child.proc.poll()
            assert code is not None
            return _read_result(Path(child.folder.name), child.index, child.arg, code, wall)
        finally:
            child.folder.cleanup()


FORK_ENV = "OAPP_SUMO_FORK"
"""Environment variable: ``0`` makes the pool and :func:`run_foreground` start their
children as new interpreters instead of forking this process."""

_CHILD_SIGNALS = {signal.SIGINT, signal.SIGTERM}
_no_fork: list[str] = []  # why this process must not be forked any more


def no_fork_from_here(reason: str) -> None:
    """From now on this process's children are new interpreters, not forks: it holds a
    state a child must not inherit (``reason``, e.g. a simulation libsumo has started: a
    second start in the same memory crashes SUMO)."""
    _no_fork.append(reason)


def forks_now() -> bool:
    """Whether a child started now (by the pool, :func:`start_in_background` or
    :func:`run_foreground`) would be a fork of this process, with its imports: on Linux,
    from a process with one Python thread (a fork copies only the calling thread, so another
    thread's locks could stay held in the child), unless ``OAPP_SUMO_FORK=0`` or
    :func:`no_fork_from_here`. The native threads of numpy's OpenBLAS are idle and re-created
    after a fork (OpenBLAS's own fork handlers)."""
    return (
        sys.platform.startswith("linux")
        and hasattr(os, "fork")
        and not _no_fork
        and threading.active_count() == 1
        and os.environ.get(FORK_ENV, "1") != "0"
    )


class _Forked:
    """A forked child, with the part of :class:`subprocess.Popen`'s interface used here."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere (SIGCHLD ignored): as Popen does
                self.returncode = 0
            else:
                if pid:
                    self.returncode = os.waitstatus_to_exitcode(status)  # -N: signal N
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        end = math.inf if timeout is None else time.perf_counter() + timeout
        while (code := self.poll()) is None:
            if time.perf_counter() >= end:
                raise subprocess.TimeoutExpired(str(self.pid), timeout or 0.0)
            time.sleep(0.005)
        return code

    def send_signal(self, signum: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, signum)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


def _fork(
    folder: Path,
    call: Callable[[], Any],
    env: Mapping[str, str] | None,
    forward: Iterable[int],
    *,
    output: Path | None = None,
    started: Callable[[_Forked], None] | None = None,
) -> _Forked:
    """Fork a child that runs ``call()`` with stdin on ``/dev/null`` and writes its result as
    :func:`child_main` does: in a session of its own, or with ``output``, in this process's
    session with its stdout and stderr into that file (as a pool's child). The child keeps
    what this process has imported, so it starts without a new interpreter's imports; the
    signals in ``forward`` get Python's default handlers in it, as in a new interpreter
    (those ignored here stay ignored).
    SIGINT and SIGTERM are blocked around the fork and again before the child ends, so that
    no handler can run this process's code in the child: it always leaves through
    ``os._exit``. ``started(child)`` is called in this process while they are still blocked,
    so that a Ctrl-C cannot come between the fork and the caller's record of the child."""
    _flush_all()  # else the child would write this process's buffered output again
    parent = os.getpid()
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, _CHILD_SIGNALS)
    try:
        with warnings.catch_warnings():  # Python 3.12+ warns of OpenBLAS's threads (above)
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        raise
    if pid:
        child = _Forked(pid)
        try:
            if started is not None:
                started(child)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending handler runs here
        return child
    code = 1
    try:  # the child: never returns
        try:
            if output is None:
                os.setsid()
            else:
                log = os.open(output, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                os.dup2(log, 1)
                os.dup2(log, 2)
                os.close(log)
                # Python's own streams on the log too, whatever the caller had put there
                sys.stdout, sys.stderr = _text_stream(1), _text_stream(2)
                if faulthandler.is_enabled():  # its report goes into the log too
                    faulthandler.enable(2)
            for signum in forward:
                if signal.getsignal(signum) == signal.SIG_IGN:
                    continue  # ignored, as a new interpreter inherits it
                handler = signal.default_int_handler if signum == signal.SIGINT else None
                signal.signal(signum, handler or signal.SIG_DFL)
            devnull = os.open(os.devnull, os.O_RDONLY)
            os.dup2(devnull, 0)
            os.close(devnull)
            os.environ.update(env or {})
            _exit_with_parent(parent)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            code = _run_forked(folder, call)
        finally:
            signal.pthread_sigmask(signal.SIG_BLOCK, _CHILD_SIGNALS)
            _flush_all()
    except BaseException:
        with contextlib.suppress(BaseException):
            traceback.print_exc()
            _flush_all()
    finally:
        os._exit(code)


def _text_stream(fd: int) -> io.TextIOWrapper:
    """A Python text stream on the descriptor ``fd``, which it leaves open when closed."""
    raw = io.FileIO(fd, "w", closefd=False)
    return io.TextIOWrapper(io.BufferedWriter(raw), encoding="utf-8", errors="replace")


def _run_forked(folder: Path, call: Callable[[], Any]) -> int:
    """In a forked child: ``call()``'s result written into ``folder``; the exit status a new
    interpreter would end with (an uncaught KeyboardInterrupt ends it by SIGINT)."""
    try:
        _call_and_write(folder, call)
        return 0
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        print(exc.code, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        traceback.print_exc()
        _flush_all()
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        os.kill(os.getpid(), signal.SIGINT)
        return 1  # not reached


def _flush_all() -> None:
    """Python's and the C library's output buffers (``os._exit`` skips both; SUMO writes
    through the latter)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


def _write_task(path: Path, fn: Callable[..., Any], arg: Any, shared: Any) -> None:
    main = sys.modules.get("__main__")
    main_file = getattr(main, "__file__", None) if fn.__module__ == "__main__" else None
    with open(path, "wb") as f:
        pickle.dump(list(sys.path), f)
        pickle.dump(main_file, f)
        has_shared = shared is not _NO_SHARED
        payload = (fn, arg, has_shared, shared if has_shared else None)
        pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL)


def _read_result(folder: Path, index: int, arg: Any, returncode: int, wall: float) -> TaskResult:
    result = folder / _RESULT
    if returncode == 0 and result.is_file():
        status, value, text, tb = pickle.loads(result.read_bytes())
        if status == "ok":
            return TaskResult(index, arg, value=value, wall_s=wall)
        return TaskResult(index, arg, error=text, traceback=tb, wall_s=wall)
    log = folder / _LOG  # absent when the child wrote to this process's terminal
    output = log.read_bytes().decode(errors="replace") if log.is_file() else ""
    lines = [ln for ln in output.splitlines() if ln.strip()]
    if returncode < 0:
        error = f"crashed: signal {-returncode} ({_signal_name(-returncode)})"
    else:
        error = f"exited with status {returncode}" + (f": {lines[-1].strip()}" if lines else "")
    return TaskResult(index, arg, error=error, traceback="\n".join(lines[-40:]), wall_s=wall)


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return "unknown signal"


def _one_line(exc: BaseException) -> str:
    text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return " ".join(line.strip() for line in text.splitlines()) or type(exc).__name__


def _failure(index: int, arg: Any, exc: BaseException, t0: float) -> TaskResult:
    return TaskResult(
        index,
        arg,
        error=_one_line(exc),
        traceback=traceback.format_exc(),
        wall_s=time.perf_counter() - t0,
    )


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """While the pool runs (in the main thread), SIGTERM raises KeyboardInterrupt."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


# -- the child --------------------------------------------------------------------------------
def _exit_with_parent(parent: int) -> None:
    """End this process when its parent dies (SIGKILL leaves it no other way to know): at
    once on Linux (the kernel sends SIGKILL, ``PR_SET_PDEATHSIG``), else within
    ``_PARENT_POLL_S`` (a watching thread, also kept on Linux as a fallback)."""
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1: PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before the call
            os._exit(3)

    def watch() -> None:
        while True:
            time.sleep(_PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(3)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def _load_main(path: str) -> None:
    """Make the parent's main script importable as ``__main__`` (its callables pickle so)."""
    import runpy
    import types

    module = types.ModuleType("__mp_main__")
    module.__dict__.update(runpy.run_path(path, run_name="__mp_main__"))
    sys.modules["__main__"] = sys.modules["__mp_main__"] = module


def child_main(folder: str, parent: int) -> None:
    """Entry point of a child: run the task in ``folder`` and write its result there."""
    _exit_with_parent(parent)
    root = Path(folder)
    with open(root / _TASK, "rb") as f:
        pickle.load(f)  # sys.path, already set
        main_file = pickle.load(f)
        if main_file:
            _load_main(main_file)
        fn, arg, has_shared, shared = pickle.load(f)
    _call_and_write(root, lambda: fn(arg, shared) if has_shared else fn(arg))


def _call_and_write(folder: Path, call: Callable[[], Any]) -> None:
    """In a child: ``call()``'s value, or its exception as one line and a traceback, pickled
    into ``folder``'s result file (renamed into place: complete or absent)."""
    try:
        data = pickle.dumps(("ok", call(), None, None), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:
        data = pickle.dumps(("error", None, _one_line(exc), traceback.format_exc()))
    tmp = folder / f".{_RESULT}.tmp"
    tmp.write_bytes(data)
    os.replace(tmp, folder / _RESULT)
