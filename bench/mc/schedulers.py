"""Where a study's tasks run: a scheduler maps a pure function over tasks, unordered.

A task is a list of episode specs (:func:`bench.mc.tasks.make_tasks`); the function returns
the task's rows. Every scheduler returns results to the client, which writes them (no shared
filesystem assumed), and a result depends only on its task: the rows are the same whatever
the scheduler, the number of workers or the order of completion.

``--scheduler`` specs (:func:`get_scheduler`):

- ``processes`` (default): a local :class:`~concurrent.futures.ProcessPoolExecutor` of
  ``--jobs`` workers (in this process for one job);
- ``serial``: in this process;
- ``threads``: a :class:`~concurrent.futures.ThreadPoolExecutor` of ``--jobs`` threads in
  this process (no process pool: what runs in parallel is what releases the GIL, MuJoCo's
  ``Batch.step``, BLAS and most of numpy; the law's Python takes turns, see
  docs/architecture.md, "Performance");
- ``dask-local``: a :class:`distributed.LocalCluster` of ``--jobs`` worker processes (one
  thread each), started by the first study of a process that asks for one and kept warm
  for the next (:func:`warm_cluster`: its workers have imported the project and compiled
  their models), shut down when the process exits (or by :func:`close_warm`);
- ``tcp://HOST:PORT``: an existing Dask scheduler (``dask scheduler``; workers started with
  ``dask worker tcp://HOST:PORT`` need only the installed project, see docs/cluster.md).

A scheduler may have ``prepare(controllers)``, which a study calls before its tasks: Dask's
sends the controllers from outside the package to its workers (:mod:`bench.mc.outside`).
On Dask a task is submitted with ``retries``: a task whose worker dies is run again on another
worker (the scheduler reschedules it; up to ``distributed.scheduler.allowed-failures`` deaths),
so a lost worker does not lose the study.

A ``tcp://`` address is probed before Dask is given it (:func:`probe_dask`): a Dask scheduler
sends its handshake as soon as it accepts a connection (the 8-byte length of its frames, then
a small msgpack message), so an address where nothing listens, a server that accepts and
never answers, or one that speaks another protocol (HTTP, SSH) fails within
``connect_timeout`` (10 s by default) with one line, instead of hanging in Dask's retries or
reading an HTTP reply as a frame length ("MemoryError: 3 EiB").
"""

from __future__ import annotations

import atexit
import logging
import socket
import struct
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, ThreadPoolExecutor, wait
from typing import Any, Protocol

from bench.errors import ConfigError, OutOfRangeError, UnknownNameError

Fn = Callable[[Any], Any]
#: seconds a ``tcp://`` scheduler has to answer (``--scheduler tcp://…``)
CONNECT_TIMEOUT = 10.0


class Scheduler(Protocol):
    """What a study needs of a scheduler."""

    #: shown in the progress line (e.g. ``processes ×2``, a Dask dashboard address)
    description: str

    def map_unordered(self, fn: Fn, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(task index, fn(task))`` as tasks complete."""
        ...

    def close(self) -> None:
        """Release workers (idempotent)."""
        ...


class Serial:
    """Run the tasks one after the other in this process."""

    description = "serial"
    #: tasks that run at once
    workers = 1

    def map_unordered(self, fn: Fn, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, t in enumerate(tasks):
            yield i, fn(t)

    def close(self) -> None:
        return None


class Processes:
    """A local pool of ``jobs`` worker processes."""

    kind = "processes"

    def __init__(self, jobs: int) -> None:
        if int(jobs) < 1:
            raise OutOfRangeError("jobs", jobs, ">= 1")
        self.jobs = self.workers = int(jobs)
        self.description = f"{self.kind} ×{self.jobs}"
        self._pool: Executor | None = None

    def _start(self) -> Executor:
        return ProcessPoolExecutor(max_workers=self.jobs)

    def map_unordered(self, fn: Fn, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if self._pool is None:
            self._pool = self._start()
        futures = {self._pool.submit(fn, t): i for i, t in enumerate(tasks)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    yield futures[f], f.result()
        finally:
            for f in pending:
                f.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class Threads(Processes):
    """A pool of ``jobs`` threads in this process (``--scheduler threads``).

    A task is the same pure function as on processes, so its rows are the same bit for bit
    (tests/test_mc_schedulers.py). The threads share this process's compiled models and
    Pinocchio models: those are read-only, and a Pinocchio call holds the GIL while it
    writes its model's data and returns a copy. An interrupt cancels the tasks not started;
    a task that is running cannot be stopped from outside and ends first (at most one task,
    ≤ 16 episodes, per thread), then ``close`` returns.
    """

    kind = "threads"

    def _start(self) -> Executor:
        return ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="mc-task")


def parse_address(address: str) -> tuple[str, int]:
    """``tcp://HOST:PORT`` as ``(HOST, PORT)``.

    Raises:
        ConfigError: another form, or a port outside 1 … 65535.
    """
    rest = address[len("tcp://"):] if address.startswith("tcp://") else ""
    host, _, port = rest.rpartition(":")
    host = host.strip("[]")  # an IPv6 literal: tcp://[::1]:8786
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ConfigError(f"a Dask scheduler address is tcp://HOST:PORT (port 1 … 65535), "
                          f"got {address!r}")
    return host, int(port)


#: the largest handshake a Dask scheduler sends (its frames' byte count; it is some 200 B)
_MAX_HANDSHAKE = 1 << 20


def probe_dask(address: str, host: str, port: int, timeout: float) -> None:
    """Check that a Dask scheduler answers at ``host:port`` within ``timeout`` seconds.

    Raises:
        ConfigError: refused, unreachable, silent or not Dask (one line naming the address).
    """
    end = time.monotonic() + timeout
    why = f"(timeout {timeout:g} s; is `dask scheduler` running there?)"
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            head = b""
            while len(head) < 8:
                sock.settimeout(max(end - time.monotonic(), 1e-3))
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    raise ConfigError(f"cannot reach the Dask scheduler at {address}: the "
                                      f"server closed the connection without a Dask "
                                      f"handshake {why}")
                head += chunk
    except TimeoutError:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: the server sent no "
                          f"Dask handshake {why}") from None
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {reason} "
                          f"{why}") from None
    (n,) = struct.unpack("=Q", head)
    if not 0 < n <= _MAX_HANDSHAKE:
        raise ConfigError(f"the server at {address} is not a Dask scheduler: its first bytes "
                          f"{head!r} are not a Dask handshake")


class Dask:
    """Tasks on a Dask cluster: a local one of ``jobs`` workers, or an existing scheduler.

    Args:
        address: ``tcp://HOST:PORT`` of a running scheduler; None: a
            :class:`distributed.LocalCluster` of ``jobs`` worker processes (one thread each,
            dashboard on a free port), this process's warm one (:func:`warm_cluster`) or,
            with ``warm=False``, one of its own, closed by :meth:`close`.
        jobs: workers of the local cluster (ignored with ``address``: the cluster has its own).
        retries: times a failed task is resubmitted (≥ 0).
        connect_timeout: seconds to reach the scheduler (> 0).
        warm: reuse (and leave warm) this process's local cluster of ``jobs`` workers.

    Raises:
        ConfigError: the address is malformed or no Dask scheduler answers there within
            ``connect_timeout`` (one line naming the address).
        OutOfRangeError: ``jobs`` < 1, ``retries`` < 0, ``connect_timeout`` ≤ 0.
    """

    def __init__(self, address: str | None = None, jobs: int = 1, *, retries: int = 3,
                 connect_timeout: float = 10.0, warm: bool = True) -> None:
        if int(jobs) < 1:
            raise OutOfRangeError("jobs", jobs, ">= 1")
        if int(retries) < 0:
            raise OutOfRangeError("retries", retries, ">= 0")
        if not connect_timeout > 0:
            raise OutOfRangeError("connect_timeout", connect_timeout, "> 0 s")
        self.address, self.retries = address, int(retries)
        self._cluster: Any = None
        self._client: Any = None
        if address is not None:  # before importing Dask (seconds on a loaded machine)
            host, port = parse_address(address)
            probe_dask(address, host, port, connect_timeout)  # Dask would retry or hang
        from distributed import Client

        if address is None:
            if warm:
                self._client = warm_cluster(int(jobs))  # closed at exit, not by close()
            else:
                self._cluster = _local_cluster(int(jobs))
                self._client = Client(self._cluster, set_as_default=False)
            self._own_client = not warm
            name = "dask-local"
        else:
            try:
                self._client = Client(address, timeout=connect_timeout, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
                raise ConfigError(f"cannot reach the Dask scheduler at {address}: {reason} "
                                  f"(timeout {connect_timeout:g} s)") from None
            self._own_client = True
            name = f"dask {address}"
        self.workers = sum(self._client.nthreads().values())
        self.dashboard = self._dashboard_link()
        board = f", dashboard {self.dashboard}" if self.dashboard else ""
        self.description = f"{name} ×{self.workers}{board}"

    def _dashboard_link(self) -> str | None:
        """The scheduler's dashboard URL (None if it runs without one)."""
        try:
            services = self._client.scheduler_info().get("services", {})
        except Exception:  # a scheduler that does not report its services
            return None
        if "dashboard" not in services:
            return None
        return str(self._client.dashboard_link)

    def prepare(self, controllers: Sequence[str]) -> None:
        """Send the controllers from outside the package to every worker, present and future
        (:mod:`bench.mc.outside`: a worker plugin with the files' bytes).

        Raises:
            ConfigError: a worker cannot install one (its error, one line: e.g. a worker of
                another version of the project, or a module reference it cannot import).
        """
        from bench.mc.outside import ControllerFiles, controller_files

        files = controller_files(controllers)
        if not files:
            return
        try:
            self._client.register_plugin(ControllerFiles(files))
        except Exception as exc:
            cause = " ".join(str(exc).split())[:300] or type(exc).__name__
            raise ConfigError(f"the workers of {self.address or 'dask-local'} could not "
                              f"install {', '.join(files)}: {cause} (do they run this version "
                              f"of the project?)") from None

    def map_unordered(self, fn: Fn, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Submit every task (explicit keys, ``retries``), yield results as they arrive.

        A result is released on the cluster once it is here; closing the iterator early
        (an interrupt) cancels the tasks still pending.
        """
        from distributed import as_completed

        run = uuid.uuid4().hex[:8]
        name = getattr(fn, "__name__", "task")
        keys = [f"{name}-{run}-{i}" for i in range(len(tasks))]
        futures = self._client.map(fn, list(tasks), key=keys, pure=False,
                                   retries=self.retries)
        index = {f.key: i for i, f in enumerate(futures)}
        pending = {f.key: f for f in futures}
        try:
            for f in as_completed(futures, loop=self._client.loop):
                result = f.result()
                pending.pop(f.key, None)
                f.release()
                yield index[f.key], result
        finally:
            if pending:
                self._client.cancel(list(pending.values()))

    def close(self) -> None:
        """Disconnect; shut a local cluster of its own down; a warm one stays (idempotent)."""
        if self._client is not None:
            if self._own_client:
                self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _local_cluster(jobs: int) -> Any:
    """A fresh :class:`distributed.LocalCluster` of ``jobs`` worker processes, one thread each
    (Dask's workers run BLAS on one thread: ``OPENBLAS_NUM_THREADS=1`` and the like)."""
    from distributed import LocalCluster

    return LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                        dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL)


#: this process's warm local clusters: workers -> (cluster, client)
_WARM: dict[int, tuple[Any, Any]] = {}


def warm_cluster(jobs: int) -> Any:
    """The client of this process's local cluster of ``jobs`` workers, started at the first
    call and kept for the next ones (the studies of one command: a leaderboard's, a
    benchmark's) until the process exits: a cluster costs seconds to start, to import the
    project on its workers and to close (docs/architecture.md, "Performance"). A cluster
    whose client lost it (closed, a dead scheduler) is replaced."""
    hit = _WARM.get(jobs)
    if hit is not None and hit[1].status == "running":
        return hit[1]
    if hit is not None:
        _close_pair(hit)
    from distributed import Client

    cluster = _local_cluster(jobs)
    client = Client(cluster, set_as_default=False)
    if not _WARM:
        atexit.register(close_warm)
    _WARM[jobs] = (cluster, client)
    return client


def has_warm_cluster(jobs: int) -> bool:
    """Whether this process keeps a warm local cluster of ``jobs`` workers."""
    return jobs in _WARM


def _close_pair(pair: tuple[Any, Any]) -> None:
    cluster, client = pair
    for x in (client, cluster):
        try:
            x.close()
        except Exception:  # a cluster already gone (its loop stopped at exit)
            pass


def close_warm(jobs: int | None = None) -> None:
    """Shut this process's warm local clusters down (None: all, at exit), or the one of
    ``jobs`` workers (idempotent)."""
    if jobs is not None:
        if jobs in _WARM:
            _close_pair(_WARM.pop(jobs))
        return
    while _WARM:
        _close_pair(_WARM.popitem()[1])


#: scheduler specs the command line accepts (``tcp://HOST:PORT`` besides these)
NAMES = ("processes", "threads", "serial", "dask-local")


def get_scheduler(spec: str | None, jobs: int) -> Scheduler:
    """The scheduler named by ``--scheduler`` (``None``: ``processes``, serial for 1 job).

    Raises:
        ConfigError: an unknown spec (listing the valid ones), ``jobs`` < 1, an unreachable
            ``tcp://`` scheduler.
    """
    if int(jobs) < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    if spec is None or spec == "processes":
        return Serial() if int(jobs) == 1 else Processes(jobs)
    if spec == "serial":
        return Serial()
    if spec == "threads":
        return Threads(jobs)
    if spec == "dask-local":
        return Dask(None, jobs)
    if spec.startswith("tcp://"):
        return Dask(spec, jobs, connect_timeout=CONNECT_TIMEOUT)
    raise UnknownNameError("scheduler", spec, (*NAMES, "tcp://HOST:PORT"))
