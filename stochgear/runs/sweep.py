"""Chunked, resumable sweeps over eps x sigma x reading x realisation, on local cores or a Dask cluster.

A sweep is the bifurcation diagram (:func:`stochgear.bifurcation`) of every
reading of the perturbation (:func:`stochgear.noise.catalogue.reading`) at every
intensity sigma, ``realisations`` realisations each. It is cut into chunks of
``eps_chunk`` eps x ``realisation_chunk`` realisations of one (reading,
sigma); each chunk is one :func:`~stochgear.bifurcation` call with
``first_realisation`` set, so a chunk is bitwise the same paths as in one
whole call (the noise of realisation ``r`` is a pure function of
``(seed, r, draw)``): the result does not depend on the chunking, the worker
count or the order the chunks finish in.

The store (a folder) holds ``index.json`` (the configuration, its hash and the
chunk list), ``chunks/<key>.nc`` (one file per finished chunk, each written
atomically) and, once every chunk is done, ``sweep.nc``. Running the same
sweep again on the store computes only the chunks that have no file; a store
made by a different configuration is refused (:class:`~stochgear.runs.store.StoreMismatch`).

Chunks run in this process, side by side on the local cores (one engine
thread each; the engine releases the GIL), or with ``client=`` (a
``distributed.Client``) as tasks on the cluster's workers, one engine thread
per task. Results come back to this process, which writes each as it
finishes, so the workers need no shared file system.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from solvers.checks import check_int, check_real
from solvers.random import check_seed
from stochgear.analysis.response import INITIAL_MODES, diagram_plan
from stochgear.core.execution import ProgressBar
from stochgear.core.manifest import make_manifest, package_versions, stamp
from stochgear.core.model import Model
from stochgear.core.run import Run
from stochgear.core.status import status_counts, status_variable
from stochgear.models.gear.pair import Gear
from stochgear.models.gear.params import GearParams, check_eps, eps_array
from stochgear.noise.catalogue import READINGS, from_spec
from stochgear.noise.combined import targets
from stochgear.runs.store import SweepStore

# the per-path variables of a diagram that a sweep keeps (the section's full state is left out: 10x the size)
PATH_VARIABLES = (
    "poincare",
    "maxima",
    "maxima_count",
    "periodicity",
    "period",
    "status",
    "final_state",
    "lle",
    "lle_stderr",
    "zero_one_K",
)


@dataclass(frozen=True)
class SweepConfig:
    """One sweep: the grid, the run settings and the chunking.

    Attributes
    ----------
    eps : sequence of float (n_eps,)
        The swept values: the gear's stiffness-variation amplitudes, each in [0, 1], or the values of
        a user ``system``'s ``parameter`` (the result's case dimension is then named after it).
    sigmas : sequence of float (n_sigma,)
        Matched intensities, each >= 0 (0: the deterministic gear).
    readings : sequence of str
        Readings of the perturbation: names from :data:`stochgear.noise.catalogue.READINGS`, or specs
        ``READING[@TARGET][=SIGMA]`` joined by ``+`` for several noises at once (``"constant+white@FT"``: the
        constant sample on ``target`` and white noise on ``FT``, both at the sweep's sigma;
        :func:`stochgear.noise.catalogue.from_spec`).
    realisations : int
        Realisations per (reading, sigma, eps); realisation ``r`` has the same noise at every eps.
    tau_periods : float
        OU correlation time in mesh periods; the white noise is matched to it.
    transient, record, steps_per_period, lyapunov, initial, model, bound :
        As in :func:`stochgear.bifurcation` (``initial`` other than ``"fixed"``
        continues along eps, so a chunk then spans every eps).
    seed : int
    eps_chunk, realisation_chunk : int
        Chunk size along eps and along the realisations.
    params : GearParams
        The gear's parameters (with ``system``, unused).
    system : Model or None
        A user system (:class:`stochgear.Model`) swept instead of the gear; ``None``: the gear.
    parameter : str or None
        The user system's swept parameter (one of its ``param_names``; required with ``system``).
    target : str
        The parameter the noise perturbs (the gear: ``eps``; a user system: one of its names).
    """

    eps: tuple
    sigmas: tuple = (0.03,)
    readings: tuple = ("constant",)
    realisations: int = 8
    tau_periods: float = 1.0
    transient: int = 600
    record: int = 100
    steps_per_period: int = 256
    lyapunov: bool = False
    initial: str = "fixed"
    model: str = "helical"
    bound: float = 1e6
    seed: int = 0
    eps_chunk: int = 16
    realisation_chunk: int = 32
    params: GearParams = field(default_factory=GearParams)
    system: Model | None = None
    parameter: str | None = None
    target: str = "eps"

    def __post_init__(self):
        eps = eps_array(self.eps)
        if eps.ndim != 1 or eps.size == 0:
            raise ValueError(f"eps must be a non-empty 1-D sequence; got shape {eps.shape}")
        if self.system is None:
            check_eps(eps)
            if self.parameter not in (None, "eps"):
                raise ValueError(f"the gear sweeps eps; got parameter={self.parameter!r}")
        elif not isinstance(self.system, Model):
            raise ValueError(f"system must be a stochgear.Model or None; got {type(self.system).__name__}")
        elif self.parameter is None:
            raise ValueError(f"a user system's sweep needs parameter (one of {self.system.system.param_names})")
        else:
            self.system.row(self.parameter)  # a name of the system's parameters
        if not isinstance(self.target, str):
            raise ValueError(f"target must be a parameter name; got {self.target!r}")
        sigmas = eps_array(self.sigmas, "sigmas")
        if sigmas.ndim != 1 or sigmas.size == 0 or not np.all(np.isfinite(sigmas) & (sigmas >= 0)):
            raise ValueError(f"sigmas must be a non-empty sequence of finite values >= 0; got {self.sigmas!r}")
        readings = (self.readings,) if isinstance(self.readings, str) else self.readings
        readings = tuple(readings) if isinstance(readings, (list, tuple)) else ()
        if not readings or any(not isinstance(r, str) or not r for r in readings):
            raise ValueError(
                f"readings must be a non-empty list of readings from {READINGS} (or specs READING[@TARGET][=SIGMA] "
                f"joined by '+'); got {self.readings!r}"
            )
        on_phase = set()  # whether each reading perturbs the mesh frequency (the gear's phase form)
        for spec in readings:  # each spec parses (its intensities are the sweep's, checked with the sigmas)
            try:
                noise = from_spec(spec, 0.01, 1.0, target=self.target)
            except ValueError as exc:
                raise ValueError(f"readings: {exc}") from None
            on_phase.add(noise.is_random and "w" in targets(noise))
        if len(set(readings)) != len(readings) or len(set(sigmas.tolist())) != sigmas.size:
            raise ValueError("readings and sigmas must not repeat a value")
        if self.system is None and len(on_phase) > 1:
            raise ValueError(
                "readings: a noise on the mesh frequency w runs the gear's phase form (one state more), so "
                f"readings with and without one cannot share a sweep; got {list(readings)}: sweep them apart"
            )
        for name, least in (
            ("realisations", 1),
            ("eps_chunk", 1),
            ("realisation_chunk", 1),
            ("transient", 0),
            ("record", 2),
            ("steps_per_period", 1),
        ):
            object.__setattr__(self, name, check_int(getattr(self, name), name, least))
        object.__setattr__(self, "seed", check_seed(self.seed))
        object.__setattr__(self, "bound", check_real(self.bound, "bound", low=0.0, low_open=True, allow_inf=True))
        if not isinstance(self.lyapunov, bool):
            raise ValueError(f"lyapunov must be True or False; got {self.lyapunov!r}")
        object.__setattr__(
            self, "tau_periods", check_real(self.tau_periods, "tau_periods (mesh periods)", low=0.0, low_open=True)
        )
        if not isinstance(self.initial, str) or self.initial not in INITIAL_MODES:
            raise ValueError(f"initial must be one of {INITIAL_MODES}; got {self.initial!r}")
        if not isinstance(self.params, GearParams):
            raise ValueError(f"params must be a GearParams; got {type(self.params).__name__}")
        if not isinstance(self.model, str):  # a name, so that the configuration can be stored and hashed
            raise ValueError(f"model must be a model name ('helical' or 'spur'); got {self.model!r}")
        object.__setattr__(self, "eps", tuple(eps.tolist()))
        object.__setattr__(self, "sigmas", tuple(sigmas.tolist()))
        object.__setattr__(self, "readings", readings)
        for r in readings:  # every remaining input (tau, steps, method stability, ...) checked before any work
            for s in sigmas:
                diagram_plan(self.swept, eps, **self.diagram_kwargs(r, float(s)))

    @property
    def swept(self) -> Gear | Model:
        """What the sweep integrates: the user ``system``, or the gear of ``params`` and ``model``.

        Returns
        -------
        Gear or Model
        """
        return Gear(self.params, model=self.model) if self.system is None else self.system

    @property
    def case_name(self) -> str:
        """The name of the swept dimension: ``eps``, or the user system's ``parameter``.

        Returns
        -------
        str
        """
        return "eps" if self.system is None else self.parameter

    def noise(self, name: str, sigma: float):
        """The noise of reading ``name`` at ``sigma`` (correlation time ``tau_periods`` mesh periods).

        Parameters
        ----------
        name : str
            One of :data:`stochgear.noise.catalogue.READINGS`, or a spec of several
            (:func:`stochgear.noise.catalogue.from_spec`).
        sigma : float

        Returns
        -------
        NoiseModel or Combined
        """
        return from_spec(name, sigma, self.tau_periods * self.swept.period, target=self.target)

    def diagram_kwargs(self, name: str, sigma: float, realisations=None, first: int = 0) -> dict:
        """The run and options of :func:`stochgear.bifurcation` for reading ``name`` at ``sigma``.

        Parameters
        ----------
        name : str
        sigma : float
        realisations : int or None
            Default: the sweep's.
        first : int
            The first realisation index: realisations ``first ... first + realisations - 1``.

        Returns
        -------
        dict
            ``run`` (:class:`stochgear.Run`) and the diagram's options.
        """
        run = Run(
            noise=self.noise(name, sigma),
            realisations=realisations or self.realisations,
            first_realisation=first,
            seed=self.seed,
            steps_per_period=self.steps_per_period,
            bound=self.bound,
        )
        options = dict(run=run, transient=self.transient, record=self.record, lyapunov=self.lyapunov)
        return options | ({} if self.system is None else {"parameter": self.parameter})

    def to_dict(self) -> dict:
        """The configuration as plain values (stored with the sweep and hashed).

        Returns
        -------
        dict
        """
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["params"] = self.params.to_dict()
        if self.system is not None:  # what identifies a user system: its name and every value it holds
            m = self.system
            out["system"] = {
                "name": m.name,
                "params": m.params.tolist(),
                "constants": list(m.constants),
                "period": m.period,
                "x0": m.x0.tolist(),
                "response": m.response,
            }
        out["eps"], out["sigmas"], out["readings"] = list(self.eps), list(self.sigmas), list(self.readings)
        return out

    @property
    def hash(self) -> str:
        """SHA-256 of the configuration and the stochgear version: what the results depend on.

        Returns
        -------
        str
        """
        text = json.dumps({"config": self.to_dict(), "stochgear": package_versions()["stochgear"]}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def chunks(self) -> list[Chunk]:
        """Every chunk, reading-major, then sigma, eps block, realisation block.

        Returns
        -------
        list of Chunk
        """
        n, R = len(self.eps), self.realisations
        e_step = self.eps_chunk if self.initial == "fixed" else n
        return [
            Chunk(r, s, a, min(n, a + e_step), b, min(R, b + self.realisation_chunk))
            for r in range(len(self.readings))
            for s in range(len(self.sigmas))
            for a in range(0, n, e_step)
            for b in range(0, R, self.realisation_chunk)
        ]

    @property
    def path_count(self) -> int:
        """The number of paths of the whole sweep: readings x sigmas x eps x realisations.

        Returns
        -------
        int
        """
        return len(self.readings) * len(self.sigmas) * len(self.eps) * self.realisations


@dataclass(frozen=True)
class Chunk:
    """Reading ``reading``, sigma ``sigma``, eps ``[e0, e1)`` and realisations ``[r0, r1)`` (indices)."""

    reading: int
    sigma: int
    e0: int
    e1: int
    r0: int
    r1: int

    @property
    def key(self) -> str:
        """The chunk's name in the store.

        Returns
        -------
        str
        """
        return f"g{self.reading}-s{self.sigma}-e{self.e0}-{self.e1}-r{self.r0}-{self.r1}"

    @property
    def paths(self) -> int:
        """The number of paths in the chunk.

        Returns
        -------
        int
        """
        return (self.e1 - self.e0) * (self.r1 - self.r0)


def compute_chunk(config: SweepConfig, chunk: Chunk) -> xr.Dataset:
    """The diagram of one chunk.

    On a Dask worker the engine runs on one thread (the worker runs tasks side by side).

    Parameters
    ----------
    config : SweepConfig
    chunk : Chunk

    Returns
    -------
    xarray.Dataset
        The :data:`PATH_VARIABLES` over (eps, realisation[, sample | peak | state]).
    """
    from stochgear.analysis.response import bifurcation

    _one_thread_on_a_worker()
    name, sigma = config.readings[chunk.reading], config.sigmas[chunk.sigma]
    eps = np.asarray(config.eps[chunk.e0 : chunk.e1])
    ds = bifurcation(
        config.swept, eps, initial=config.initial, **config.diagram_kwargs(name, sigma, chunk.r1 - chunk.r0, chunk.r0)
    )
    manifest = ds.attrs["manifest"]
    ds = ds[[v for v in PATH_VARIABLES if v in ds]]
    ds.attrs = {"sweep_hash": config.hash, "chunk": chunk.key, "manifest": manifest}
    return stamp(ds)  # the diagram's manifest, with the digest of the variables kept: a chunk reruns on its own


def _one_thread_on_a_worker() -> None:
    try:
        from distributed import get_worker

        get_worker()
    except (ImportError, ValueError):
        return
    import numba

    numba.set_num_threads(1)


@dataclass
class SweepRun:
    """The outcome of :func:`run_sweep`: the Dataset and what this call did."""

    dataset: xr.Dataset
    computed: list = field(default_factory=list)  # chunk keys computed by this call
    reused: list = field(default_factory=list)  # chunk keys found finished in the store
    status_counts: dict = field(default_factory=dict)
    chunk_seconds: dict = field(default_factory=dict)  # wall time of each chunk computed here (not on a cluster)
    wall_seconds: float = 0.0

    @property
    def flagged(self) -> int:
        """The number of flagged paths (status other than 0) among the computed chunks.

        Returns
        -------
        int
        """
        return sum(n for k, n in self.status_counts.items() if k != "ok")


def run_sweep(
    config: SweepConfig, store: str | Path | None = None, *, client=None, progress: bool = False, log=None
) -> SweepRun:
    """Run (or resume) a sweep.

    With ``store`` every finished chunk is written at once, and chunks already
    in the store are read, not recomputed; ``sweep.nc`` is written at the end,
    chunk by chunk (the sweep need not fit in memory), and ``dataset`` is that
    file opened lazily (dask arrays; ``.load()`` reads it).

    Parameters
    ----------
    config : SweepConfig
    store : str or Path or None
        The sweep's folder (:class:`SweepStore`); ``None``: in memory only.
    client : distributed.Client or None
        Runs the chunks on its cluster (default: here, one after another).
    progress : bool
        A bar over the chunks.
    log : callable or None
        Receives one line per finished chunk.

    Returns
    -------
    SweepRun
        ``dataset`` with dims (reading, sigma, eps, realisation[, sample | peak | state]), the chunk
        timings and the status counts.
    """
    if not isinstance(config, SweepConfig):
        raise ValueError(f"config must be a SweepConfig; got {type(config).__name__}")
    t0 = time.perf_counter()
    log = log or (lambda msg: None)
    st = SweepStore(store, config) if store is not None else None
    chunks = config.chunks()
    done = st.done() if st is not None else set()
    pending = [c for c in chunks if c.key not in done]
    results, outcome = {}, SweepRun(dataset=None, reused=[c.key for c in chunks if c.key in done])
    log(
        f"sweep {config.hash[:12]}: {len(chunks)} chunks, {len(outcome.reused)} already in the store, "
        f"{len(pending)} to compute" + (f" on {_describe(client)}" if client is not None else " here")
    )
    bar = ProgressBar.open(progress and bool(pending), len(pending), "sweep", client=client, unit="chunk")

    def finished(chunk, ds, seconds=None):  # numpydoc ignore=GL08
        if st is not None:
            st.write_chunk(chunk, ds)
            st.release(chunk)
        else:
            results[chunk.key] = ds
        outcome.computed.append(chunk.key)
        if seconds is not None:
            outcome.chunk_seconds[chunk.key] = seconds
        log(f"chunk {chunk.key} done ({len(outcome.computed) + len(outcome.reused)}/{len(chunks)})")
        if bar is not None:
            bar.update(1)

    def reused_elsewhere(chunk):  # numpydoc ignore=GL08
        outcome.reused.append(chunk.key)
        log(f"chunk {chunk.key} computed by another run ({len(outcome.computed) + len(outcome.reused)}/{len(chunks)})")
        if bar is not None:
            bar.update(1)

    mine = _claimed(st, pending, reused_elsewhere)
    try:
        if client is None:
            _run_here(config, mine, finished)
        else:
            _run_on_cluster(client, config, mine, finished)
    finally:
        if bar is not None:
            bar.close()
        if st is not None:
            st.release()
    import dask

    # assembled here, never on a cluster's workers (they may not see the store's files)
    with dask.config.set(scheduler="synchronous"):
        if st is None:
            outcome.dataset = assemble(config, results).compute()
        else:  # chunk by chunk from the files into sweep.nc
            st.folder.dataset("sweep.nc", assemble(config, {c.key: st.read_chunk(c) for c in chunks}))
            outcome.dataset = xr.open_dataset(st.path / "sweep.nc", chunks={})
    outcome.status_counts = status_counts(outcome.dataset.status)
    outcome.wall_seconds = time.perf_counter() - t0
    return outcome


#: yielded by :func:`_claimed` before it waits on another run's chunk: finish (and release) what is in flight
DRAIN = object()


def _claimed(st: SweepStore | None, pending: list, reused_elsewhere):
    """The pending chunks this run computes, in order.

    With a store, each chunk is claimed (:meth:`SweepStore.claim`) before it is yielded. A chunk that
    another run holds is passed over, and after the others waited for: then it is reused if that run
    finished it, else computed here. Before each wait :data:`DRAIN` is yielded, so that this run holds
    no chunk while it waits (two runs waiting on each other's chunks cannot deadlock).
    """
    if st is None:
        yield from pending
        return
    held_elsewhere = []
    for chunk in pending:
        if not st.claim(chunk, wait=False):
            held_elsewhere.append(chunk)
        elif st.is_done(chunk):  # finished by another run since this one looked
            st.release(chunk)
            reused_elsewhere(chunk)
        else:
            yield chunk
    for chunk in held_elsewhere:
        yield DRAIN
        st.claim(chunk, wait=True)
        if st.is_done(chunk):
            st.release(chunk)
            reused_elsewhere(chunk)
        else:
            yield chunk


def _run_here(config: SweepConfig, chunks, finished) -> None:
    """The chunks in this process: the first alone (it compiles the kernel, on every engine thread), then
    the rest side by side on ``numba.get_num_threads()`` threads, one engine thread each (the engine releases
    the GIL), at most two per thread in flight, written in completion order."""
    import numba

    threads = numba.get_num_threads()
    first = True
    in_flight: dict = {}
    pool = ThreadPoolExecutor(max_workers=threads)

    def drain(left: int) -> None:  # numpydoc ignore=GL08
        while len(in_flight) > left:
            finished_now, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for future in finished_now:
                finished(in_flight.pop(future), *future.result())

    try:
        for chunk in chunks:
            if chunk is DRAIN:
                drain(0)
            elif first or threads == 1:
                drain(0)
                finished(chunk, *_timed(config, chunk, threads))
                first = False
            else:
                drain(2 * threads - 1)
                in_flight[pool.submit(_timed, config, chunk, 1)] = chunk
        drain(0)
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _timed(config: SweepConfig, chunk: Chunk, engine_threads: int) -> tuple:
    """``(dataset, seconds)`` of one chunk computed with ``engine_threads`` engine threads (set for this thread)."""
    import numba

    numba.set_num_threads(engine_threads)
    t = time.perf_counter()
    ds = compute_chunk(config, chunk)
    return ds, time.perf_counter() - t


def _describe(client) -> str:
    try:
        n = len(client.scheduler_info()["workers"])
    except Exception:  # a client without scheduler info: say what it is
        return type(client).__name__
    return f"{n} Dask worker{'s' if n != 1 else ''}"


def _run_on_cluster(client, config: SweepConfig, chunks, finished) -> None:
    """Submit the chunks (at most four per worker, and 16, in flight); write each as it completes, in
    completion order."""
    import distributed

    try:
        limit = max(16, 4 * len(client.scheduler_info()["workers"]))
    except Exception:  # a client without scheduler info
        limit = 16
    in_flight: dict = {}
    completed = distributed.as_completed()

    def drain(left: int) -> None:  # numpydoc ignore=GL08
        while len(in_flight) > left:
            future = next(completed)
            finished(in_flight.pop(future), future.result())

    try:
        for chunk in chunks:
            if chunk is DRAIN:
                drain(0)
                continue
            drain(limit - 1)
            future = client.submit(compute_chunk, config, chunk, pure=False)
            in_flight[future] = chunk
            completed.add(future)
        drain(0)
    except BaseException:
        client.cancel(list(in_flight))
        raise


def assemble(config: SweepConfig, parts: dict) -> xr.Dataset:
    """The sweep Dataset from its chunk Datasets; ``peak`` padded with NaN.

    The variables are dask arrays made of the chunks' own (so chunks opened lazily from a store are
    read only when the result is written or loaded). Adds ``lle_mean``, ``lle_ci_low``,
    ``lle_ci_high`` (reading, sigma, eps) across the realisations when the sweep has the LLE (these
    load ``lle``), and the manifest.

    Parameters
    ----------
    config : SweepConfig
    parts : dict of str to xarray.Dataset
        ``{chunk key: Dataset}`` of every chunk.

    Returns
    -------
    xarray.Dataset
    """
    import dask.array as da

    chunks = config.chunks()
    first = parts[chunks[0].key]
    n_peak = max(parts[c.key].sizes["peak"] for c in chunks)
    # nested [reading][sigma][eps block][realisation block], in the order config.chunks() lists them
    grid: dict = {}
    for c in chunks:
        grid.setdefault(c.reading, {}).setdefault(c.sigma, {}).setdefault(c.e0, []).append(c)
    data = {}
    for name in (v for v in PATH_VARIABLES if v in first):
        var = first[name]

        def piece(chunk, name=name, var=var):
            arr = da.asarray(parts[chunk.key][name].data)
            if "peak" in var.dims and arr.shape[-1] < n_peak:
                pad = da.full(arr.shape[:-1] + (n_peak - arr.shape[-1],), np.nan, dtype=arr.dtype)
                arr = da.concatenate([arr, pad], axis=-1)
            return arr[None, None]

        cat = da.concatenate  # realisation blocks (axis 3), then eps blocks (2), sigmas (1), readings (0)
        whole = cat(
            [
                cat(
                    [
                        cat([cat([piece(c) for c in grid[g][s][e0]], axis=3) for e0 in sorted(grid[g][s])], axis=2)
                        for s in sorted(grid[g])
                    ],
                    axis=1,
                )
                for g in sorted(grid)
            ],
            axis=0,
        )
        data[name] = (("reading", "sigma") + var.dims, whole, dict(var.attrs))
    data["status"] = status_variable(data["status"][1], data["status"][0])
    if "lle" in data:
        lle, stderr = np.asarray(data["lle"][1]), np.asarray(data["lle_stderr"][1])
        data.update(_lle_across_realisations(lle, stderr, config.case_name))
    R, case = config.realisations, config.case_name
    coords = {
        "reading": ("reading", list(config.readings), {"long_name": "reading of the perturbation"}),
        "sigma": ("sigma", np.asarray(config.sigmas), {"long_name": "matched noise intensity", "units": "1"}),
        case: (case, np.asarray(config.eps), dict(first[case].attrs)),
        "realisation": ("realisation", np.arange(R), {"long_name": "realisation index"}),
    }
    for name in ("sample", "state"):
        if name in first.coords:
            coords[name] = (name, np.asarray(first[name].values), dict(first[name].attrs))
    return xr.Dataset(
        data,
        coords=coords,
        attrs={
            "title": f"stochgear sweep: bifurcation diagrams over reading x sigma x {case} x realisation",
            "sweep_hash": config.hash,
            "manifest": make_manifest("sweep", **config.to_dict()),
        },
    )


def _lle_across_realisations(lle: np.ndarray, stderr: np.ndarray, case: str) -> dict:
    """``lle_mean`` and its interval per (reading, sigma, case), as :func:`stochgear.bifurcation` gives them."""
    from stochgear.analysis.exponents import BATCHES, lle_variables

    n_g, n_s, n_e, R = lle.shape
    per = [lle_variables(lle[g, s], stderr[g, s], case, BATCHES) for g in range(n_g) for s in range(n_s)]
    out = {}
    for name in ("lle_mean", "lle_ci_low", "lle_ci_high"):
        stacked = np.stack([p[name][1] for p in per]).reshape(n_g, n_s, n_e)
        out[name] = (("reading", "sigma", case), stacked, per[0][name][2])
    return out


def chunk_cost(run: SweepRun, config: SweepConfig) -> dict:
    """Measured cost of the chunks computed here.

    Parameters
    ----------
    run : SweepRun
    config : SweepConfig

    Returns
    -------
    dict
        ``chunks``, and the medians ``seconds_per_chunk`` and ``seconds_per_path_period``.
    """
    by_key = {c.key: c for c in config.chunks()}
    secs = np.array([s for s in run.chunk_seconds.values()])
    periods = config.transient + config.record
    per_path_period = np.array([s / (by_key[k].paths * periods) for k, s in run.chunk_seconds.items()])
    return {
        "chunks": secs.size,
        "seconds_per_chunk": float(np.median(secs)) if secs.size else math.nan,
        "seconds_per_path_period": float(np.median(per_path_period)) if secs.size else math.nan,
    }


def local_cluster(workers: int):
    """A ``distributed`` LocalCluster of ``workers`` processes, one thread each, and its Client.

    Parameters
    ----------
    workers : int

    Returns
    -------
    distributed.Client
    """
    workers = check_int(workers, "workers", 1)
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster)
