"""Independent tasks run here, one after the other, or on a Dask cluster (an embedded local one,
or a running one at ``tcp://host:port``): what ``marse sweep`` and ``marse faults`` share. Dask
is the optional extra ``sweep``; without it only ``scheduler="none"`` runs.

The embedded cluster is this machine's and this run's alone: its scheduler and workers listen on
127.0.0.1 only and speak TLS with credentials made for the run (in memory, never on disk), so no
other process, even on this machine, can submit work to it; Dask's HTTP servers (distributed
starts one per scheduler and worker whatever the dashboard option) serve nothing, on 127.0.0.1
at a free port. A running cluster named by ``tcp://host:port`` is the user's choice, reached as
they set it up.
"""

import logging
import os
from collections.abc import Callable, Sequence
from importlib.util import find_spec
from urllib.parse import urlsplit

from marsecli.errors import InputError

__all__ = [
    "SCHEDULER_HELP",
    "check_scheduler",
    "check_workers",
    "local_cluster",
    "max_workers",
    "run_tasks",
]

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


def check_scheduler(scheduler: str) -> str:
    """``scheduler`` if it is ``local``, ``none`` or a well-formed ``tcp://host:port`` (a host, a
    port from 1 to 65535, nothing else), else an :class:`InputError`; ``local`` also needs the
    'sweep' extra installed (Dask, and cryptography for the cluster's credentials)."""
    if scheduler == "local" and not all(map(find_spec, ("distributed", "cryptography"))):
        raise _needs_extra("the embedded Dask cluster")
    if scheduler in ("local", "none"):
        return scheduler
    try:
        parts = urlsplit(scheduler)
        port = parts.port
    except ValueError:  # a port out of range or not a number
        port = None
    if (
        scheduler != f"tcp://{parts.netloc}"  # no path, query or fragment
        or not parts.hostname
        or not port
        or not parts.netloc.endswith(f":{port}")
        or parts.username is not None
        or any(c.isspace() or not c.isprintable() for c in scheduler)
    ):
        raise InputError(
            f"the scheduler is local, none or tcp://host:port, not {scheduler!r}",
            remedy="scheduler",
        )
    return scheduler


def _needs_extra(what: str) -> InputError:
    return InputError(
        f"{what} needs the 'sweep' extra (pip install 'marse[sweep]')", remedy="scheduler"
    )


def local_cluster(workers: int):
    """An embedded cluster on 127.0.0.1 speaking TLS with this run's credentials (module
    docstring), and those credentials."""
    import dask
    from distributed import LocalCluster
    from distributed.security import Security

    security = Security.temporary()
    no_pages = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}
    with dask.config.set(no_pages):  # the workers' processes are given this configuration too
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            protocol="tls://",
            security=security,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
            silence_logs=logging.CRITICAL,  # its own logs are not the command's output
        )
    return cluster, security


def _client(scheduler: str, workers: int):
    """A Dask client and the cluster it started (None for a running cluster)."""
    try:
        from distributed import Client
    except ImportError:
        raise _needs_extra("the Dask scheduler") from None
    if scheduler == "local":
        cluster, security = local_cluster(workers)
        return Client(cluster, security=security), cluster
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
    cluster, where ``shared`` is sent to every worker once). ``workers`` and ``scheduler`` are
    checked before any task starts (:func:`check_workers`, :func:`check_scheduler`). On a
    cluster, a task that raises (its worker died, it was cancelled) ends the run, or is kept as
    ``keep(fail(task, exception))`` if ``fail`` is given."""
    check_workers(workers)
    check_scheduler(scheduler)
    if scheduler == "none":
        for task in tasks:
            keep(function(*shared, *task))
        return
    if not tasks:
        return
    from distributed import as_completed

    client, cluster = _client(scheduler, workers)
    tornado = logging.getLogger("tornado.application")
    tornado.addFilter(_cancel_race)
    # The cluster's own silencing is undone inside cluster.close(), before its comms have
    # closed: a comm closed by a signal then logged its traceback at INFO on the command's
    # stderr. distributed's logger stays quiet until the cluster is gone.
    distributed = logging.getLogger("distributed")
    level = distributed.level
    distributed.setLevel(logging.CRITICAL)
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
        tornado.removeFilter(_cancel_race)
        distributed.setLevel(level)


def _cancel_race(record: logging.LogRecord) -> bool:
    """False for tornado's report that distributed's ``sync`` could not cancel its call on
    Ctrl-C (its ``cancel`` callback's ``future`` not yet bound: a NameError): the interrupt is
    the command's to report, in one line."""
    error = record.exc_info[1] if record.exc_info else None
    return not (isinstance(error, NameError) and "'future'" in str(error))
