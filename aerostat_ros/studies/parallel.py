"""Running a study's independent tasks on any concurrent.futures executor, with a progress bar."""

from __future__ import annotations

import multiprocessing
import multiprocessing.context
import os
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from contextlib import contextmanager

EXECUTORS = ("process", "thread", "serial", "dask")


class SerialExecutor(Executor):
    """Runs each task in the calling process when it is submitted (the baseline the parallel ones beat)."""

    def submit(self, fn, /, *args, **kwargs):
        from concurrent.futures import Future

        f = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            f.set_exception(exc)
        return f


@contextmanager
def make_executor(kind: str = "process", workers: int | None = None, scheduler: str | None = None):
    """An executor by name; the process pool is the default (the model is CPU-bound numba code).

    ``dask``: the tasks go to a dask.distributed cluster, the one at ``scheduler`` (tcp://HOST:PORT) or, without
    one, a LocalCluster of ``workers`` single-threaded worker processes on 127.0.0.1 started for the run.
    """
    if kind not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {kind!r}")
    if scheduler is not None and kind != "dask":
        raise ValueError("a scheduler address goes with the dask executor only")
    if kind == "serial":
        yield SerialExecutor()
        return
    if kind == "dask":
        with dask_client(workers, scheduler) as client:
            yield client.get_executor()
        return
    workers = workers or os.cpu_count() or 1
    if kind == "process":
        pool = ProcessPoolExecutor(workers, mp_context=OneThreadSpawnContext())
    else:
        pool = ThreadPoolExecutor(workers)
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@contextmanager
def caller_environment_kept():
    """On leaving, the process's environment variables are as they were on entering (what was added removed, what
    was changed put back)."""
    before = dict(os.environ)
    try:
        yield
    finally:
        for name in set(os.environ) - set(before):
            del os.environ[name]
        for name, value in before.items():
            if os.environ.get(name) != value:
                os.environ[name] = value


class OneThreadProcess(multiprocessing.context.SpawnProcess):
    """A spawned worker that runs one BLAS/OpenMP thread and one numba thread (as Dask's nanny starts its
    workers): the pool is the parallelism, and the threads of one worker, spinning after each small call, take the
    cores of the others (measured: a 2-process pool no faster than one process without the BLAS setting; two
    workers each flying 8 Gymnasium episodes on the batch's parallel kernels, 3 times slower without the numba
    one).  The settings are in the environment the child is started with: the caller's own is set only for the
    instant of the start and put back at once (its numba, which has launched its threads, refuses to compile once
    NUMBA_NUM_THREADS says another number)."""

    def start(self):
        with caller_environment_kept():
            os.environ.update({name: "1" for name in ONE_THREAD if name not in os.environ})
            super().start()


class OneThreadSpawnContext(multiprocessing.context.SpawnContext):
    """The spawn start method, its workers OneThreadProcess."""
    Process = OneThreadProcess


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A dask.distributed Client: connected to ``scheduler``, or to a LocalCluster of its own (stopped after)."""
    from distributed import Client, LocalCluster

    if scheduler:
        if not scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")):
            raise ValueError(f"a Dask scheduler address looks like tcp://HOST:PORT, got {scheduler!r}")
        client = Client(scheduler, timeout="20s")
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    # the workers' sampling profiler (every 10 ms) is for a dashboard this cluster does not have; off, it leaves
    # its share of the cores to the tasks
    # the nanny sets the BLAS ones in the environment it spawns a worker with (and leaves them in its own process,
    # the caller's: put back after the start); numba's is set in each worker as it starts (its env)
    with caller_environment_kept(), dask.config.set({"distributed.worker.profile.enabled": False,
                                                     "distributed.admin.system-monitor.gil.enabled": False}):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None, silence_logs=40,
                               env={"NUMBA_NUM_THREADS": "1"})
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_all(executor: Executor, fn, items, progress: bool = False, label: str = ""):
    """[fn(item) for item in items], computed on the executor, in the order of items."""
    items = list(items)
    futures = {executor.submit(fn, item): i for i, item in enumerate(items)}
    results = [None] * len(items)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(items), desc=label, unit="task", leave=False)
    try:
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return results
