"""The engine of batches and sweeps: Dask distributed, one run per task, one thread per worker process.

libsumo holds one simulation per process, so every Dask worker is a process with one thread; it starts
libsumo once and reloads it for every later run, and keeps the parsed networks (``cosim.batch``'s
per-process state). By default :func:`connect` starts a ``LocalCluster`` of N such workers (N = the
cores this process may use, no more than its memory holds at the memory limit: :attr:`Settings.n_workers`);
``scheduler`` uses an existing cluster (``dask scheduler`` + ``dask worker ADDRESS
--nthreads 1``) by its address or scheduler file.

A task is any object with ``run(deadline) -> dict`` (the run's summary row; ``deadline`` is a
``time.monotonic()`` value the run checks itself), ``failed(status) -> dict`` (the row of a run that did
not finish) and ``cleanup()`` (remove what a run that died left). :func:`run` gives every task a row:

- a run that raises, or passes its wall-time budget at a check of its own: the row the task returns;
- a run still going ``HARD_GRACE_S`` after its budget (C code that hangs does not check): ``timeout``,
  its worker restarted by its nanny;
- a worker process that dies (a crash in SUMO, Dask's memory limit, a kill): ``worker died`` for the
  run it was running (known from the start event each run sends), the other runs go on; a task that
  lost its worker before it started is submitted again (at most ``MAX_ATTEMPTS`` times);
- Ctrl-C (or SIGTERM): the runs not finished are ``interrupted``; :func:`run` returns within about a
  second with what finished.

Results do not depend on the number of workers: each run is a pure function of its scenario file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from tqdm import tqdm

from cosim.errors import InputError

DEFAULT_TIME_BUDGET_S = 300.0  # wall time of one run; an NCAP-length run takes well under 1 s
DEFAULT_MEMORY_LIMIT = "2GiB"  # per worker process; Dask's nanny restarts a worker at 95 % of it
MIN_MEMORY_LIMIT = 512 * 2**20  # [bytes]: below it an idle worker would be restarted over and over
NO_WORKERS_S = 60.0  # a cluster without a worker this long fails the runs left (else they wait forever)
HARD_GRACE_S = 10.0  # a run not back this long after its budget is stopped from outside
MAX_ATTEMPTS = 3  # submissions of a task whose worker died before the task started
START_TOPIC = "cosim-run-start"  # the event a run sends when it starts: {"key", "worker"}
POLL_S = 0.05  # how often the client looks at finished runs, budgets and Ctrl-C [s]

# Dask settings of a cluster cosim starts (and asks of one it joins, see _tune_scheduler): a task whose
# worker dies is not retried on another worker (a crash would take them all); one task per worker thread
DASK_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.memory.target": False,  # no spilling: a run's data lives in its own task
    "distributed.worker.memory.spill": False,
    "distributed.worker.memory.pause": False,
    "distributed.worker.memory.terminate": 0.95,
    "distributed.admin.system-monitor.gil.enabled": False,
}


class Task(Protocol):
    def run(self, deadline: float) -> dict: ...
    def failed(self, status: str) -> dict: ...
    def cleanup(self) -> None: ...


@dataclass(frozen=True)
class Settings:
    """Where and how runs execute."""

    workers: int = 0  # local worker processes; 0: the number of cores
    scheduler: str | None = None  # an existing cluster: tcp://host:port, or a scheduler file (JSON)
    time_budget_s: float = DEFAULT_TIME_BUDGET_S  # wall time of one run [s]
    memory_limit: str = DEFAULT_MEMORY_LIMIT  # of each local worker process (Dask's format: "2GiB")
    progress: bool = True  # a tqdm bar on stderr
    hard_grace_s: float = HARD_GRACE_S  # after the budget, a run that has not returned is stopped [s]

    def __post_init__(self) -> None:
        if self.workers < 0:
            raise InputError(f"--workers: expected at least 1, got {self.workers}")
        if not self.time_budget_s > 0:
            raise InputError(f"--time-budget-s: expected a positive number of seconds, got {self.time_budget_s}")
        from dask.utils import parse_bytes

        try:
            if not str(self.memory_limit).strip():  # Dask reads "" as 0 bytes
                raise ValueError("no size")
            limit = parse_bytes(self.memory_limit)
        except (ValueError, TypeError, OverflowError):
            raise InputError(
                f"--memory-limit: expected a size such as 2GiB or 800MB, got {self.memory_limit!r}"
            ) from None
        if self.scheduler and Path(self.scheduler).is_file():  # before a sweep writes its variant files
            _check_scheduler_file(Path(self.scheduler))
        if limit < MIN_MEMORY_LIMIT:
            raise InputError(
                f"--memory-limit: expected at least 512MiB (a worker with SUMO loaded uses about 250 MB), "
                f"got {self.memory_limit!r}"
            )
        if not self.scheduler and self.workers > 1:  # a local cluster: its workers' limits within this machine
            fits, total = _workers_that_fit(limit)
            if self.workers > fits:
                workers = "worker" if fits == 1 else "workers"
                raise InputError(
                    f"--workers {self.workers}: at most {fits} local {workers} of --memory-limit {self.memory_limit} "
                    f"fit the {total / 2**30:.1f} GiB this process may use (lower --memory-limit, or use --scheduler)"
                )

    @property
    def n_workers(self) -> int:
        """Local worker processes: ``workers``, else one a core this process may run on, but no more than
        its memory holds at ``memory_limit`` each (a 64-core machine of 32 GiB gets 16 workers of 2 GiB)."""
        if self.workers:
            return self.workers
        from dask.system import CPU_COUNT  # the CPU affinity and a cgroup's CPU quota, not the host's cores
        from dask.utils import parse_bytes

        return max(1, min(CPU_COUNT, _workers_that_fit(parse_bytes(self.memory_limit))[0]))


def _workers_that_fit(limit_bytes: int) -> tuple[int, int]:
    """How many local workers of ``limit_bytes`` each the memory this process may use holds (at least 1),
    and that memory [bytes]: the host's, a cgroup's (a container, a Slurm job) or RLIMIT_RSS, the least."""
    from distributed.system import memory_limit

    total = memory_limit()
    return max(1, total // limit_bytes), total


@dataclass
class Outcome:
    rows: dict[int, dict]  # task index -> its row, for every task
    interrupted: bool  # Ctrl-C or SIGTERM: the unfinished tasks' rows say "interrupted"
    workers: int  # worker threads of the cluster
    start_s: float  # cluster start-up (or connection) wall time [s]
    run_s: float = 0.0  # from the first submission to the last row [s]


# --- the cluster ----------------------------------------------------------------------------------


def _ignore_sigint_plugin():
    """A worker plugin: the worker process ignores SIGINT (a terminal's Ctrl-C goes to the whole process
    group; the client stops the runs and the cluster, the workers must not die first with tracebacks).
    Built here so that importing this module does not import distributed."""
    from distributed import WorkerPlugin

    class IgnoreSigint(WorkerPlugin):
        name = "cosim-ignore-sigint"

        def setup(self, worker) -> None:
            with contextlib.suppress(ValueError):  # not the main thread: leave it
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreSigint()


def _quiet_logs() -> None:
    """Dask's own logging (worker restarts, lost connections) is noise beside the bar and the summary."""
    for name in ("distributed", "distributed.worker", "distributed.nanny", "distributed.scheduler"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _tune_scheduler(dask_scheduler) -> None:
    """On a cluster cosim joins: the allowed failures and saturation of :data:`DASK_CONFIG`."""
    dask_scheduler.allowed_failures = 0
    dask_scheduler.WORKER_SATURATION = 1.0


def _check_scheduler_file(path: Path) -> None:
    """A scheduler file (what ``dask scheduler --scheduler-file`` writes) is JSON with the address;
    Dask itself asserts on anything else."""
    import json

    try:
        address = json.loads(path.read_text(encoding="utf-8")).get("address")
    except (ValueError, AttributeError):  # not JSON (or not UTF-8), or JSON that is no object
        address = None
    if not isinstance(address, str):
        raise InputError(f"--scheduler {path}: not a scheduler file (JSON with an 'address', as Dask writes it)")


CONNECT_S = 10.0  # a scheduler that does not answer within this is none [s]


def _client_within(make: Callable[[], object], target: str) -> object:
    """``make()``'s Dask client, within :data:`CONNECT_S`; else, or where it fails in any way, one line
    naming ``target``. Dask's own timeout covers the connection, not a server that takes it and never
    speaks (that hung), and a server speaking something else made it raise anything (a MemoryError for
    a length it read from the bytes)."""
    box: dict[str, object] = {}

    def attempt() -> None:
        try:
            box["client"] = make()
        except BaseException as e:  # whatever it raised, reported below in this thread
            box["error"] = e

    thread = threading.Thread(target=attempt, name="cosim-connect", daemon=True)
    thread.start()
    thread.join(CONNECT_S)  # Dask gives up on a connection at 8 s, with its own message
    if thread.is_alive():
        raise InputError(f"--scheduler {target}: cannot connect (no Dask scheduler answered within {CONNECT_S:g} s)")
    e = box.get("error")
    if isinstance(e, KeyboardInterrupt):
        raise e
    if e is not None:
        first = (str(e).splitlines() or [""])[0][:200]
        raise InputError(f"--scheduler {target}: cannot connect ({type(e).__name__}: {first})") from None
    return box["client"]


@contextlib.contextmanager
def connect(settings: Settings) -> Iterator:
    """A Dask client: of a new local cluster, or of ``settings.scheduler``; closed (and the local
    cluster's workers ended) on exit."""
    import dask
    from distributed import Client, LocalCluster

    _quiet_logs()
    cluster = None
    with dask.config.set(DASK_CONFIG):
        if settings.scheduler:
            target = settings.scheduler
            if Path(target).is_file():
                client = _client_within(lambda: Client(scheduler_file=target, timeout="8s"), target)
            else:
                client = _client_within(lambda: Client(target, timeout="8s"), target)
            with contextlib.suppress(Exception):  # a scheduler that refuses run_on_scheduler keeps its own
                client.run_on_scheduler(_tune_scheduler)
        else:
            cluster = LocalCluster(
                n_workers=settings.n_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                scheduler_port=0,
                dashboard_address=":0",  # a free port (the dashboard needs bokeh, which may be absent)
                memory_limit=settings.memory_limit,
                silence_logs=logging.CRITICAL,
            )
            client = Client(cluster)
    stopped = False
    try:
        client.register_plugin(_ignore_sigint_plugin())
        yield client
    except BaseException:  # Ctrl-C, or an error of the client: workers may be in the middle of runs
        stopped = True
        raise
    finally:
        if cluster is not None and stopped:
            _kill_workers(cluster)  # a worker in a run would finish it first (seconds); its results are not wanted
        with contextlib.suppress(Exception):
            client.close(timeout=2)
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close(timeout=5)


def _kill_workers(cluster) -> None:
    """SIGKILL the worker processes of a local cluster (their nannies, in this process, then close)."""
    for nanny in list(getattr(cluster, "workers", {}).values()):
        pid = getattr(nanny, "pid", None)
        if pid:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


def worker_threads(client) -> int:
    return sum(client.nthreads().values()) or 1


# --- the runs -------------------------------------------------------------------------------------


def _remote(task: Task, budget_s: float) -> dict:
    """On a worker: announce the start (the client's clock for the hard limit, and who ran what when a
    worker dies), then run with the deadline."""
    from distributed import get_worker

    deadline = time.monotonic() + budget_s
    with contextlib.suppress(ValueError):  # not on a Dask worker
        w = get_worker()
        w.log_event(START_TOPIC, {"key": str(w.get_current_task()), "worker": w.address})
        threads = getattr(getattr(w, "state", None), "nthreads", 1)
        if threads > 1:  # two runs at once in one process would share SUMO's one simulation
            return task.failed(
                f"error: worker {w.address} has {threads} threads; cosim runs one simulation a process: start "
                "its workers with dask worker --nthreads 1"
            )
    return task.run(deadline)


class _Starts:
    """Start events of the runs, as the client received them: key -> (monotonic time, worker)."""

    def __init__(self) -> None:
        self.at: dict[str, tuple[float, str]] = {}
        self.lock = threading.Lock()

    def __call__(self, event) -> None:
        _, msg = event
        with self.lock:
            self.at[msg["key"]] = (time.monotonic(), msg["worker"])

    def get(self, key: str) -> tuple[float, str] | None:
        with self.lock:
            return self.at.get(key)


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """SIGTERM stops the runs like Ctrl-C (what a batch system sends before it kills)."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def run(
    tasks: list[Task], settings: Settings, on_row: Callable[[int, dict], None] | None = None, desc: str = "runs",
    before_runs: Callable[[], None] | None = None,
) -> Outcome:  # fmt: skip
    """Every task on the cluster; ``on_row(index, row)`` as each finishes (in the client's thread).

    ``before_runs()`` is called once the cluster is up (or reached), before the first task is sent: what
    the tasks read (a sweep's variant files, the output folder) is written only when they can run. With
    no tasks it is called at once and no cluster starts. Ctrl-C or SIGTERM before it was called raises
    KeyboardInterrupt: nothing was written, so there are no rows to report."""
    rows: dict[int, dict] = {}
    if not tasks:  # nothing to run (a resumed sweep that is complete): no cluster
        if before_runs is not None:
            before_runs()
        return Outcome(rows, False, 0, 0.0, 0.0)
    bar = None
    t0 = time.perf_counter()
    interrupted = False
    reached = before_runs is None  # whether before_runs has run (or there is none)

    def finish(i: int, row: dict) -> None:
        rows[i] = row
        bar.update()
        if on_row is not None:
            on_row(i, row)

    start_s, workers, run_s = 0.0, 0, 0.0
    with sigterm_interrupts():
        try:
            # no more local workers than runs: a worker beyond them would only start (about 250 MB, 1 s)
            local = dataclasses.replace(settings, workers=min(settings.n_workers, len(tasks)))
            with connect(settings if settings.scheduler else local) as client:
                start_s = time.perf_counter() - t0
                workers = worker_threads(client)
                if before_runs is not None:
                    before_runs()
                    reached = True
                # after connecting: a cluster that cannot be reached is one line, without a bar at 0
                bar = tqdm(total=len(tasks), desc=desc, unit="run", disable=not settings.progress, file=sys.stderr)
                t1 = time.perf_counter()
                _loop(client, tasks, settings, finish)
                run_s = time.perf_counter() - t1
                bar.close()  # before the cluster's shut-down
        except KeyboardInterrupt:  # the local cluster's workers are killed on the way out (connect)
            if not reached:
                raise
            interrupted = True
    if bar is not None:
        bar.close()
    for i, t in enumerate(tasks):
        if i not in rows:
            t.cleanup()
            rows[i] = t.failed("interrupted")
    return Outcome(rows, interrupted, workers, start_s, run_s)


def _loop(client, tasks: list[Task], settings: Settings, finish: Callable[[int, dict], None]) -> None:
    """Submit, collect, enforce the hard limit; on Ctrl-C, cancel what is left and raise again."""
    starts = _Starts()
    client.subscribe_topic(START_TOPIC, starts)
    runs = _Runs(client, tasks, settings, finish, starts)
    for i in range(len(tasks)):
        runs.submit(i, 0)
    runs.seen_workers_s = time.monotonic()
    try:
        while runs.live:
            runs.collect()
            now = time.monotonic()
            runs.stop_overdue(now)
            runs.check_workers(now)
            if runs.live:
                time.sleep(POLL_S)
    except KeyboardInterrupt:
        with contextlib.suppress(Exception):
            client.cancel(list(runs.live), force=True)
        raise


class _Runs:
    """The client's view of the runs in flight; ``finish(index, row)`` gives a task its row, once.

    ``live``: future -> (task index, attempt) of every run submitted and not yet given a row;
    ``seen_workers_s``, ``next_look_s``: ``time.monotonic()`` of the last look that found a worker, and
    of the next look [s].
    """

    def __init__(self, client, tasks: list[Task], settings: Settings, finish: Callable[[int, dict], None],
                 starts: _Starts) -> None:  # fmt: skip
        from distributed import as_completed

        self.client, self.tasks, self.settings, self.finish, self.starts = client, tasks, settings, finish, starts
        self.token = uuid.uuid4().hex[:8]
        self.live: dict = {}
        # with_results: the client fetches each row as soon as its run finishes, so a worker that dies
        # right after (in its next run) cannot take the row with it
        self.ac = as_completed(with_results=True, raise_errors=False)
        self.seen_workers_s, self.next_look_s = time.monotonic(), 0.0

    def submit(self, i: int, attempt: int) -> None:
        key = f"cosim-{self.token}-{i}-{attempt}"
        fut = self.client.submit(_remote, self.tasks[i], self.settings.time_budget_s, key=key, pure=False, retries=0)
        self.live[fut] = (i, attempt)
        self.ac.add(fut)

    def collect(self) -> None:
        """The rows of the runs that came back since the last call (without waiting)."""
        for fut, result in self.ac.next_batch(block=False):
            if fut not in self.live:  # cancelled by the hard limit (stop_overdue)
                continue
            i, attempt = self.live.pop(fut)
            if isinstance(result, dict):  # a run's row (a failed run's too); else the exception it raised
                self.finish(i, result)
            else:
                self._failed(fut, i, attempt)

    def _failed(self, fut, i: int, attempt: int) -> None:
        """A run that raised, or whose worker died: submitted again if it had not started, else its row."""
        from distributed.scheduler import KilledWorker

        err = fut.exception() if fut.status == "error" else None
        if not isinstance(err, KilledWorker):
            msg = f"{type(err).__name__}: {err}" if err is not None else fut.status
            self.finish(i, self.tasks[i].failed(f"error: {msg.splitlines()[0] if msg else 'unknown'}"))
        elif self.starts.get(fut.key) is None and attempt + 1 < MAX_ATTEMPTS:
            self.submit(i, attempt + 1)  # its worker died before it started: not its fault
        else:
            self.tasks[i].cleanup()
            why = f"(a crash; the {self.settings.memory_limit} memory limit; a kill)"
            self.finish(i, self.tasks[i].failed(f"worker died: its process ended during the run {why}"))

    def stop_overdue(self, now: float) -> None:
        """Runs still going ``hard_grace_s`` after their budget (at monotonic ``now`` [s]): a timeout row
        each, their workers restarted in the background."""
        limit_s = self.settings.time_budget_s + self.settings.hard_grace_s
        for fut, (i, _) in list(self.live.items()):
            started = self.starts.get(fut.key)
            if started is not None and now - started[0] > limit_s:
                del self.live[fut]
                fut.cancel()
                threading.Thread(target=_restart, args=(self.client, started[1], self.tasks[i]), daemon=True).start()
                why = f"started (budget {self.settings.time_budget_s:g} s); its worker was restarted"
                self.finish(i, self.tasks[i].failed(f"timeout: still running {limit_s:g} s after it {why}"))

    def check_workers(self, now: float) -> None:
        """Every 2 s: is there still a worker to run what is left? Without one for ``NO_WORKERS_S``, the
        runs left fail (else they would wait forever)."""
        if now <= self.next_look_s:
            return
        self.next_look_s = now + 2.0
        if self.client.scheduler_info(n_workers=-1).get("workers"):
            self.seen_workers_s = now
        elif now - self.seen_workers_s > NO_WORKERS_S:
            for fut, (i, _) in list(self.live.items()):
                del self.live[fut]
                fut.cancel()
                self.finish(i, self.tasks[i].failed(f"error: the cluster had no worker for {NO_WORKERS_S:g} s"))


def _restart(client, worker: str, task: Task) -> None:
    """End a worker stuck in a run (its nanny starts a new one), then clean up after the run."""
    with contextlib.suppress(Exception):
        client.restart_workers([worker], timeout=30, raise_for_error=False)
    task.cleanup()
