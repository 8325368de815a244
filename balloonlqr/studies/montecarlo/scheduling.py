"""Chunks, their seeds, and the schedulers that run them.

The samples are cut into chunks of ``chunk_size``; chunk i draws its points
of the unit cube from the i-th child of ``numpy.random.SeedSequence(seed).spawn``
(:func:`chunk_seeds`).  What a chunk computes depends only on its index (and
on ``chunk_size``, which cuts the stream), and every chunk runs with one BLAS
thread (see :mod:`balloonlqr.studies.montecarlo.chunk`), so the results are
the same whichever scheduler runs the chunks and however many workers it has:
in-process, a ``LocalCluster`` or any Dask scheduler (:func:`map_chunks`).
"""

from __future__ import annotations

import contextlib
import ipaddress
import re
import tempfile
from dataclasses import replace

import numpy as np

from ...model.params import BalloonParams
from ..progress import bar
from ..uncertainty import Spec
from .chunk import ChunkTask, run_chunk
from .scenario import Design, Scenario
from ... import lazy

pd = lazy.module("pandas")  # executed at first use (balloonlqr.lazy)

__all__ = ["SCHEDULERS", "MAIN_STREAM", "STRESS_STREAM", "check_scheduler", "chunk_seeds", "chunk_tasks", "map_chunks", "run_tasks", "run_study"]

#: Accepted ``scheduler`` values besides a Dask scheduler address.
SCHEDULERS = ("none", "local")


def check_scheduler(name: str, scheduler) -> str:
    """``"none"``, ``"local"`` or a Dask scheduler address (``tcp://host:port``, ``tls://host:port``).

    An address must name a host (a name of dot-separated labels of at most 63 letters, digits,
    hyphens and underscores; an IPv4 address; or an IPv6 address in brackets) and a port in
    1..65535, so that an address no scheduler can listen on is refused before the run, not after
    Dask's connection timeout.

    Raises
    ------
    ValueError
        ``name = value: why``.
    """
    if isinstance(scheduler, str) and scheduler in SCHEDULERS:
        return scheduler
    address = re.fullmatch(r"(?:tcp|tls)://(?P<host>\[[^\s\]]*\]|[^\s:/\[\]]*):(?P<port>[0-9]+)",
                           scheduler) if isinstance(scheduler, str) else None
    if address is None:
        raise ValueError(f"{name} = {scheduler!r}: must be 'none' (in-process), 'local' (a LocalCluster) or "
                         "the address of a Dask scheduler, e.g. 'tcp://10.0.0.5:8786'")
    port = int(address["port"])
    if not 1 <= port <= 65535:
        raise ValueError(f"{name} = {scheduler!r}: the port {address['port']} is outside 1..65535")
    why = _host_problem(address["host"])
    if why:
        raise ValueError(f"{name} = {scheduler!r}: {why}")
    return scheduler


def _host_problem(host: str) -> str:
    """Why ``host`` (from a scheduler address) cannot name a machine, or ``""``."""
    if not host:
        return "the address names no host, e.g. 'tcp://10.0.0.5:8786'"
    if host.startswith("["):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            return f"the host {host!r} is not an IPv6 address in brackets, e.g. [::1]"
        return ""
    if re.fullmatch(r"[0-9.]+", host):
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            return f"the host {host!r} is not an IPv4 address (four numbers 0..255, e.g. 10.0.0.5)"
        return ""
    label = r"[A-Za-z0-9_](?:[A-Za-z0-9_-]{0,61}[A-Za-z0-9_])?"
    if len(host) > 253 or not re.fullmatch(rf"{label}(?:\.{label})*\.?", host):
        return (f"the host {host!r} is not a host name (dot-separated labels of letters, digits, '-' and "
                "'_', each at most 63 characters, not starting or ending with '-')")
    return ""


#: The seed streams of a study: the main samples', and the stress test's own (issue 21: the stress test used
#: to reuse the main stream, so that its columns the stress test does not change equalled the main rows').
MAIN_STREAM, STRESS_STREAM = 0, 1


def chunk_seeds(seed: int, n_chunks: int, stream: int = MAIN_STREAM) -> list[np.random.SeedSequence]:
    """One independent stream per chunk: ``SeedSequence(seed).spawn(n_chunks)`` for the main stream, and
    ``SeedSequence([seed, stream]).spawn(n_chunks)`` for another (a root of its own)."""
    root = np.random.SeedSequence(seed if stream == MAIN_STREAM else [seed, stream])
    return root.spawn(n_chunks)


def chunk_tasks(n: int, chunk_size: int, seed: int | None, *, u: np.ndarray | None = None,
                stream: int = MAIN_STREAM, **common) -> list[ChunkTask]:
    """The chunks of ``n`` samples: seeded by :func:`chunk_seeds`, or cut from the given points ``u`` (n, d)."""
    starts = list(range(0, n, chunk_size))
    seeds = chunk_seeds(seed, len(starts), stream) if u is None else [None] * len(starts)
    return [ChunkTask(i, s, min(chunk_size, n - s), seeds[i], u=None if u is None else u[s:s + chunk_size],
                      **common) for i, s in enumerate(starts)]


def map_chunks(fn, tasks, scheduler: str, *, n_workers: int = 2, desc: str = "chunks") -> list:
    """``[fn(t) for t in tasks]``, in order: in-process, on a LocalCluster, or on a Dask scheduler.

    On a cluster each task runs numba with one thread (a worker has one).  A LocalCluster's
    scheduler and workers keep their scratch space (Dask's ``dask-scratch-space``) in a temporary
    folder of their own, removed after the cluster has closed, so that nothing is left in ``$TMPDIR``.
    When the command shows progress (:mod:`~balloonlqr.studies.progress`), a bar named ``desc``
    counts the chunks done, in-process and on a cluster alike.
    """
    scheduler = check_scheduler("scheduler", scheduler)
    if scheduler == "none":
        return [fn(t) for t in bar(tasks, desc, total=len(tasks))]
    from dask.distributed import Client, LocalCluster, as_completed  # a cluster only: 0.5 s to import

    tasks = [replace(t, threads=1) for t in tasks]
    with contextlib.ExitStack() as stack:
        if scheduler == "local":
            scratch = stack.enter_context(tempfile.TemporaryDirectory(prefix="balloonlqr-dask-"))
            # the scheduler and the workers each make their dask-scratch-space: both in ``scratch``
            cluster = stack.enter_context(LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                                       dashboard_address=None, local_directory=scratch,
                                                       scheduler_kwargs={"local_directory": scratch}))
            client = stack.enter_context(Client(cluster))
        else:
            client = stack.enter_context(Client(scheduler))
        futures = client.map(fn, tasks, pure=False)
        for _ in bar(as_completed(futures), desc, total=len(futures)):
            pass
        return client.gather(futures)


def run_tasks(tasks: list[ChunkTask], scheduler: str = "none", *, n_workers: int = 2,
              desc: str = "chunks") -> pd.DataFrame:
    """Run the chunks with :func:`~balloonlqr.studies.montecarlo.chunk.run_chunk`; one row per sample, in order."""
    parts = map_chunks(run_chunk, tasks, scheduler, n_workers=n_workers, desc=desc)
    return pd.DataFrame({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})


def run_study(n_samples: int, seed: int, spec: Spec, scenario: Scenario, nominal: BalloonParams,
              design: Design, *, chunk_size: int = 500, scheduler: str = "none", n_workers: int = 2,
              desc: str = "Monte Carlo chunks", full: bool = True, stream: int = MAIN_STREAM) -> pd.DataFrame:
    """Run every sample; one row per sample (see :func:`~balloonlqr.studies.montecarlo.chunk.run_chunk`).

    Parameters
    ----------
    n_samples, seed : int
        How many plants, and the seed of their SeedSequence.
    spec : Spec
        From :func:`balloonlqr.studies.uncertainty.parse_spec`.
    scenario : Scenario
    nominal : BalloonParams
        The nominal plant the factors multiply.
    design : Design
        The nominal controller.
    chunk_size : int
        Samples per chunk (per task): fixed, so that the chunks, and so the
        results, do not depend on the scheduler.
    scheduler : str
        ``"none"``, ``"local"`` (a ``LocalCluster`` of ``n_workers``
        processes) or a Dask scheduler's address.
    desc : str
        The name of the chunks' progress bar, shown when the command shows progress.
    full : bool
        False: the step run and its linearised stability only (no Eq. (46),
        μ variation or hold), as the benchmark times it.
    stream : int
        The seed stream (:func:`chunk_seeds`): :data:`MAIN_STREAM`, or :data:`STRESS_STREAM` for the
        stress test.
    """
    tasks = chunk_tasks(n_samples, chunk_size, seed, stream=stream, spec=spec, scenario=scenario, nominal=nominal, design=design,
                        full=full)
    return run_tasks(tasks, scheduler, n_workers=n_workers, desc=desc)
