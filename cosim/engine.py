"""The engine of batches and sweeps: Dask distributed, one run per task, one thread per worker process.

libsumo holds one simulation per process, so every Dask worker is a process with one thread; it starts
libsumo once and reloads it for every later run, and keeps the parsed networks (``cosim.batch``'s
per-process state). By default :func:`connect` starts a ``LocalCluster`` of N such workers (N = the
number of cores); ``scheduler`` uses an existing cluster (``dask scheduler`` + ``dask worker ADDRESS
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
            limit = parse_bytes(self.memory_limit)
        except (ValueError, TypeError):
            raise InputError(
                f"--memory-limit: expected a size such as 2GiB or 800MB, got {self.memory_limit!r}"
            ) from None
        if limit < MIN_MEMORY_LIMIT:
            raise InputError(
                f"--memory-limit: expected at least 512MiB (a worker with SUMO loaded uses about 250 MB), "
                f"got {self.memory_limit!r}"
            )

    @property
    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1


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
            try:
                if Path(target).is_file():
                    client = Client(scheduler_file=target, timeout="10s")
                else:
                    client = Client(target, timeout="10s")
            except (OSError, TimeoutError, ValueError) as e:
                raise InputError(f"--scheduler {target}: cannot connect ({type(e).__name__}: {e})") from None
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
def _sigterm_interrupts() -> Iterator[None]:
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
    tasks: list[Task], settings: Settings, on_row: Callable[[int, dict], None] | None = None, desc: str = "runs"
) -> Outcome:
    """Every task on the cluster; ``on_row(index, row)`` as each finishes (in the client's thread)."""
    rows: dict[int, dict] = {}
    if not tasks:  # nothing to run (a resumed sweep that is complete): no cluster
        return Outcome(rows, False, 0, 0.0, 0.0)
    bar = tqdm(total=len(tasks), desc=desc, unit="run", disable=not settings.progress, file=sys.stderr)
    t0 = time.perf_counter()
    interrupted = False

    def finish(i: int, row: dict) -> None:
        rows[i] = row
        bar.update()
        if on_row is not None:
            on_row(i, row)

    start_s, workers, run_s = 0.0, 0, 0.0
    with _sigterm_interrupts():
        try:
            with connect(settings) as client:
                start_s = time.perf_counter() - t0
                workers = worker_threads(client)
                t1 = time.perf_counter()
                if tasks:
                    _loop(client, tasks, settings, finish)
                run_s = time.perf_counter() - t1
                bar.close()  # before the cluster's shut-down
        except KeyboardInterrupt:  # the local cluster's workers are killed on the way out (connect)
            interrupted = True
    bar.close()
    for i, t in enumerate(tasks):
        if i not in rows:
            t.cleanup()
            rows[i] = t.failed("interrupted")
    return Outcome(rows, interrupted, workers, start_s, run_s)


def _loop(client, tasks: list[Task], settings: Settings, finish: Callable[[int, dict], None]) -> None:
    """Submit, collect, enforce the hard limit; on Ctrl-C, cancel what is left and raise again."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    starts = _Starts()
    client.subscribe_topic(START_TOPIC, starts)
    token = uuid.uuid4().hex[:8]
    live: dict = {}  # future -> (task index, attempt)
    ac = as_completed()
    budget = settings.time_budget_s

    def submit(i: int, attempt: int) -> None:
        fut = client.submit(_remote, tasks[i], budget, key=f"cosim-{token}-{i}-{attempt}", pure=False, retries=0)
        live[fut] = (i, attempt)
        ac.add(fut)

    for i in range(len(tasks)):
        submit(i, 0)
    seen_workers, next_look = time.monotonic(), 0.0
    try:
        while live:
            for fut in ac.next_batch(block=False):
                if fut not in live:  # cancelled by the hard limit below
                    continue
                i, attempt = live.pop(fut)
                if fut.status == "finished":
                    finish(i, fut.result())
                    continue
                err = fut.exception() if fut.status == "error" else None
                if isinstance(err, KilledWorker):
                    if starts.get(fut.key) is None and attempt + 1 < MAX_ATTEMPTS:
                        submit(i, attempt + 1)  # its worker died before it started: not its fault
                        continue
                    tasks[i].cleanup()
                    finish(
                        i,
                        tasks[i].failed(
                            "worker died: its process ended during the run "
                            f"(a crash; the {settings.memory_limit} memory limit; a kill)"
                        ),
                    )
                else:
                    msg = f"{type(err).__name__}: {err}" if err is not None else fut.status
                    finish(i, tasks[i].failed(f"error: {msg.splitlines()[0] if msg else 'unknown'}"))
            now = time.monotonic()
            for fut, (i, _) in list(live.items()):
                started = starts.get(fut.key)
                if started is not None and now - started[0] > budget + settings.hard_grace_s:
                    del live[fut]
                    fut.cancel()
                    threading.Thread(target=_restart, args=(client, started[1], tasks[i]), daemon=True).start()
                    finish(
                        i,
                        tasks[i].failed(
                            f"timeout: still running {budget + settings.hard_grace_s:g} s after it "
                            f"started (budget {budget:g} s); its worker was restarted"
                        ),
                    )
            if now > next_look:  # every 2 s: is there still a worker to run what is left?
                next_look = now + 2.0
                if client.scheduler_info(n_workers=-1).get("workers"):
                    seen_workers = now
                elif now - seen_workers > NO_WORKERS_S:
                    for fut, (i, _) in list(live.items()):
                        del live[fut]
                        fut.cancel()
                        finish(i, tasks[i].failed(f"error: the cluster had no worker for {NO_WORKERS_S:g} s"))
            if live:
                time.sleep(POLL_S)
    except KeyboardInterrupt:
        with contextlib.suppress(Exception):
            client.cancel(list(live), force=True)
        raise


def _restart(client, worker: str, task: Task) -> None:
    """End a worker stuck in a run (its nanny starts a new one), then clean up after the run."""
    with contextlib.suppress(Exception):
        client.restart_workers([worker], timeout=30, raise_for_error=False)
    task.cleanup()
