"""The engine: Ray, one task per chunk of runs, each run calling the in-process runner.

Without an address, :func:`ray_cluster` starts a local Ray on this machine with ``workers``
CPUs and keeps all its traffic on loopback: ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` in the
environment before ray is imported (Ray reads it at import) puts Ray in its single-machine mode,
the one it uses on macOS and Windows, in which the node's address is 127.0.0.1 and every
server listens there only. Its workers import the flight code as they start, before any task
reaches them (:data:`PRELOAD_MODULES`; a worker starts about when ``ray.init`` returns, so the
driver resolves the campaign meanwhile). With an address it joins that Ray cluster, whose workers
import the flight code with their first task unless the cluster was started with
``RAY_preload_python_modules=tailsitter_bringup.campaign.engine``. Either way Ray is shut down on
the way out, also after an error or Ctrl-C.

A task flies a chunk of runs one after the other and yields each run's runs.csv row as it
finishes (a Ray streaming generator: every row reaches the driver at once, not at the end of
the chunk). Chunks are guided (:func:`chunk_size`): large while many runs are left, one run
each at the end, so Ray's cost per task is paid once per chunk and no worker waits long for
the last ones. A run that raises is an ``error`` row with the exception's message. A worker
that dies (or is killed) is an ``error`` row for the run it was flying, the first of its chunk
without a row; the chunk's runs it had not started go back to the front of the queue. Tasks
are not retried, so a run that kills its worker does not kill three more. Ray reuses its worker
processes, so numba's compiled kernels are loaded from their ``cache=True`` files once per
worker, not once per run (``campaign_bench`` measures the first run of a worker against the
others).
"""
from __future__ import annotations

import logging
import math
import os
import signal
import socket
import threading
from collections import deque
from contextlib import contextmanager
from typing import Callable, Iterator

from ..flight.runner import run_inprocess
from .runset import RunSpec
from .table import error_row, result_row

LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
LOOPBACK = "127.0.0.1"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")
"""--address hosts joined in loopback mode (a head started in loopback mode on this machine)."""
CONNECT_TIMEOUT_S = 10.0
OBJECT_STORE_BYTES = 256 * 2**20
"""Local Ray's shared-memory object store: configs and rows are small."""
QUEUED_PER_CPU = 2
"""Chunks in flight per CPU: a worker that finishes one finds its next already queued."""
CHUNKS_PER_CPU = 2
"""Guided chunking: a chunk takes 1 / (CHUNKS_PER_CPU x CPUs) of the runs not yet handed out."""
MAX_CHUNK_RUNS = 32
"""Runs per chunk at most (a long campaign's first chunks)."""
PRELOAD_MODULES = [__name__]
"""Imported by each worker of a local Ray as it starts, before it takes a task (Ray's
``preload_python_modules``): the flight code, which a worker would otherwise import when its first
chunk arrives. The driver resolves the campaign meanwhile."""
TASK_NAME = "fly_rows"
"""The task's name; a worker running one shows ``ray::fly_rows`` as its process title."""


class EngineError(RuntimeError):
    """Ray could not be started or joined as asked."""


def _split_address(address: str) -> tuple[str, int] | None:
    """(host, port) of ``HOST:PORT``; None for ``auto`` or a ``ray://`` client address."""
    if address == "auto" or "://" in address:
        return None
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise EngineError(f"--address {address!r}: expected HOST:PORT (the head's GCS, e.g. 10.0.0.5:6379) or auto")
    return host, int(port)


def _check_reachable(host: str, port: int) -> None:
    """Fail at once on an address nothing listens at (ray.init would wait for it for minutes)."""
    try:
        socket.create_connection((host.strip("[]"), port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        raise EngineError(f"cannot join Ray at {host}:{port}: {err}") from None


@contextmanager
def ray_cluster(workers: int | None = None, address: str | None = None) -> Iterator[int]:
    """A local Ray with ``workers`` CPUs (default: all of this machine's), or the cluster at
    ``address``; yields the number of CPUs the runs may use. A cluster whose head is at a
    loopback address (``ray start --head`` in loopback mode on this machine) is joined in
    loopback mode too."""
    host_port = None if address is None else _split_address(address)
    if host_port is not None:
        _check_reachable(*host_port)
    loopback = address is None or (host_port is not None and host_port[0] in LOOPBACK_HOSTS)
    if loopback:
        os.environ[LOOPBACK_ENV] = "0"
    import ray

    common = {"log_to_driver": False, "logging_level": logging.WARNING}
    # Ray's servers start with SIGINT blocked (a signal mask is inherited): a terminal's Ctrl-C,
    # sent to the whole process group, then reaches only this driver, which cancels the runs and
    # shuts Ray down in order. Here it is held while Ray starts and acts right after.
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    # ray.init takes SIGTERM over (a Python handler, then its core's C++ failure handler, which
    # kills the driver without a word); the caller's handler (the CLI's: stop as Ctrl-C does) is
    # put back once Ray is up.
    on_sigterm = signal.getsignal(signal.SIGTERM)
    try:
        if address is None:
            ray.init(address="local", num_cpus=workers or os.cpu_count(), include_dashboard=False,
                     object_store_memory=OBJECT_STORE_BYTES,
                     _system_config={"preload_python_modules": PRELOAD_MODULES}, **common)
        else:
            ray.init(address=address, **common)
    except (ConnectionError, ValueError, RuntimeError) as err:
        raise EngineError(f"cannot {'start a local Ray' if address is None else 'join Ray at ' + address}: {err}") from None
    finally:
        if threading.current_thread() is threading.main_thread() and on_sigterm is not None:
            signal.signal(signal.SIGTERM, on_sigterm)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        if loopback and ray.util.get_node_ip_address() != LOOPBACK:
            raise EngineError(f"the local Ray runs on {ray.util.get_node_ip_address()}, not {LOOPBACK}: "
                              "ray was imported before this process set " + LOOPBACK_ENV)
        cpus = int(ray.cluster_resources().get("CPU", 0))
        if cpus < 1:
            raise EngineError("the Ray cluster has no CPU to run on")
        yield cpus
    finally:
        ray.shutdown()


def fly_row(cfg, spec: RunSpec, known_columns: list[str]) -> dict[str, str]:
    """Fly one run in this worker and return its runs.csv row (``error`` if it raised)."""
    host = socket.gethostname()
    try:
        return result_row(spec, run_inprocess(cfg, spec.seed).metrics, host, known_columns)
    except Exception as exc:  # noqa: BLE001  (any failure of a run is that run's error row)
        return error_row(spec, f"{type(exc).__name__}: {exc}", host)


def fly_rows(configs: dict, specs: list[RunSpec], known_columns: list[str]) -> Iterator[dict[str, str]]:
    """Fly a chunk of runs in this worker in their order, yielding each one's row as it
    finishes; ``configs`` holds the resolved config of every run of the chunk by digest."""
    for spec in specs:
        yield fly_row(configs[spec.config], spec, known_columns)


def chunk_size(left: int, cpus: int) -> int:
    """Runs in the next chunk when ``left`` runs are not yet handed out to ``cpus`` CPUs:
    ceil(left / (CHUNKS_PER_CPU x cpus)), between 1 and MAX_CHUNK_RUNS."""
    return max(1, min(MAX_CHUNK_RUNS, math.ceil(left / (CHUNKS_PER_CPU * cpus))))


def run_all(runs: list[RunSpec], configs: dict, known_columns: list[str], cpus: int,
            on_row: Callable[[dict[str, str]], None]) -> None:
    """Fly every run on the running Ray, ``on_row`` called with each row as it finishes (in
    finishing order). Ctrl-C (KeyboardInterrupt) propagates; the runs in flight end with Ray's
    shutdown (cancelling them first can crash Ray 2.61's driver when one finishes meanwhile:
    "Tried to complete task that was not pending")."""
    import ray

    task = ray.remote(fly_rows).options(num_cpus=1, max_retries=0, name=TASK_NAME)
    known = list(known_columns)
    queue = deque(runs)
    pending: dict = {}  # chunk's ObjectRefGenerator -> its runs without a row yet, in flying order

    def submit() -> None:  # the chunk's configs by value (~8 kB each; Ray inlines up to 100 kB a task)
        while queue and len(pending) < QUEUED_PER_CPU * cpus:
            chunk = [queue.popleft() for _ in range(chunk_size(len(queue), cpus))]
            pending[task.remote({s.config: configs[s.config] for s in chunk}, chunk, known)] = deque(chunk)

    submit()
    while pending:  # Ctrl-C leaves the runs in flight to ray.shutdown (driver gone: its tasks end)
        ready, _ = ray.wait(list(pending), num_returns=1)
        for chunk in ready:
            left = pending[chunk]
            try:
                row = ray.get(next(chunk))
            except StopIteration:  # every run of the chunk has its row
                del pending[chunk]
                continue
            except ray.exceptions.RayError as err:  # the worker died, or the task could not run
                del pending[chunk]
                flying, *unstarted = left
                queue.extendleft(reversed(unstarted))  # they fly in a later chunk
                on_row(error_row(flying, f"{type(err).__name__}: {err}"))
                continue
            left.popleft()
            on_row(row)
        submit()
