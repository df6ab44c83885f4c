"""Independent tasks run here, one after the other, or on a Dask cluster (an embedded local one,
or a running one at ``tcp://host:port``): what ``marse sweep`` and ``marse faults`` share. Dask
is the optional extra ``sweep``; without it only ``scheduler="none"`` runs."""

from collections.abc import Callable, Sequence

from marsecli.errors import InputError

__all__ = ["SCHEDULER_HELP", "run_tasks"]

SCHEDULER_HELP = (
    "local (an embedded Dask cluster), tcp://host:port (a running one) or none (one after the "
    "other, here; no Dask needed)."
)


def _client(scheduler: str, workers: int):
    """A Dask client and the cluster it started (None for a running cluster)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "the Dask scheduler needs the 'sweep' extra (pip install 'marse[sweep]'); "
            "--scheduler none runs the tasks here"
        ) from None
    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        return Client(cluster), cluster
    if not scheduler.startswith("tcp://"):
        raise InputError(f"--scheduler: local, none or tcp://host:port, not '{scheduler}'")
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
) -> None:
    """``keep(function(*shared, *task))`` for every task, as each finishes (in any order on a
    cluster, where ``shared`` is sent to every worker once)."""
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
        futures = [client.submit(function, *common, *task, pure=False) for task in tasks]
        for future in as_completed(futures):
            keep(future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
