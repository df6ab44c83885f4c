"""Independent tasks run here, one after the other, or on a Dask cluster (an embedded local one,
or a running one at ``tcp://host:port``): what ``marse sweep`` and ``marse faults`` share. Dask
is the optional extra ``sweep``; without it only ``scheduler="none"`` runs."""

import logging
import os
import warnings
from collections.abc import Callable, Sequence

from marsecli.errors import InputError

__all__ = ["SCHEDULER_HELP", "check_workers", "max_workers", "run_tasks"]

SCHEDULER_HELP = (
    "local (an embedded Dask cluster), tcp://host:port (a running one) or none (one after the "
    "other, here; no Dask needed)."
)


def max_workers() -> int:
    """The most workers an embedded cluster may start: four per CPU of this machine."""
    return 4 * (os.cpu_count() or 1)


def check_workers(workers: int) -> int:
    """``workers`` if it is a sane number of worker processes, else an :class:`InputError`."""
    most = max_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= most:
        raise InputError(
            f"the workers must number 1 to {most} (at most four per CPU of this machine), not "
            f"{workers}",
            remedy="workers",
        )
    return workers


def _client(scheduler: str, workers: int):
    """A Dask client and the cluster it started (None for a running cluster)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "the Dask scheduler needs the 'sweep' extra (pip install 'marse[sweep]')",
            remedy="scheduler",
        ) from None
    if scheduler == "local":
        with warnings.catch_warnings():  # its HTTP port taken by another cluster: no matter
            warnings.filterwarnings("ignore", "Port .* is already in use", UserWarning)
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,  # its own warnings are not the command's output
            )
        return Client(cluster), cluster
    if not scheduler.startswith("tcp://"):
        raise InputError(
            f"the scheduler is local, none or tcp://host:port, not '{scheduler}'",
            remedy="scheduler",
        )
    try:
        return Client(scheduler, timeout="10s"), None
    except (OSError, TimeoutError) as exc:
        raise InputError(f"no Dask scheduler at {scheduler} ({exc})") from None


def run_tasks(
    function: Callable,
    tasks: Sequence[tuple],
    keep: Callable,
    *,
    shared: tuple = (),
    scheduler: str = "none",
    workers: int = 2,
    fail: Callable | None = None,
) -> None:
    """``keep(function(*shared, *task))`` for every task, as each finishes (in any order on a
    cluster, where ``shared`` is sent to every worker once). ``workers`` is checked before any
    task starts (:func:`check_workers`). On a cluster, a task that raises (its worker died, it
    was cancelled) ends the run, or is kept as ``keep(fail(task, exception))`` if ``fail`` is
    given."""
    check_workers(workers)
    if scheduler == "none":
        for task in tasks:
            keep(function(*shared, *task))
        return
    if not tasks:
        return
    from distributed import as_completed

    client, cluster = _client(scheduler, workers)
    try:
        common = [client.scatter(value, broadcast=True) for value in shared]
        futures = {client.submit(function, *common, *task, pure=False): task for task in tasks}
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # the worker died or the task was cancelled
                if fail is None:
                    raise
                result = fail(futures[future], exc)
            keep(result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
