r"""Seeded runs for regression suites: run a result again from its manifest, and compare two results with
tolerances that mean something for dynamics.

Every analysis stores in its ``manifest`` attribute what it was called with, the package versions, the
platform and a digest of its arrays (:mod:`stochgear.core.manifest`). :func:`rerun` reads a result (a Dataset or
a NetCDF file; :func:`rerun_store` each chunk of a sweep store), checks it, runs the same analysis again and
compares the two:

* **bitwise**: the new result's digest equals the stored one (expected on the same platform and package
  versions: the runs are bitwise reproducible);
* :func:`compare`, per case (eps, or a user system's case):

  - where the response is **periodic** (the periodicity class is ``period-k`` in both results, from the
    diagram's ``periodicity`` or from classifying the section), the values path by path,
    ``|a - b| <= atol + rtol |b|``: a periodic response is stable, so a small change of the inputs gives
    a small change of the output;
  - elsewhere (quasi-periodic, chaotic, noisy) a path is not reproducible beyond rounding (a change of
    1e-13 grows to O(1) at the rate of the largest Lyapunov exponent), so **statistics**: the set of
    periodicity classes, each path's largest Lyapunov exponent within ``z`` standard errors of both, every
    estimate with a standard error (moments, densities) within ``z`` combined standard errors, and the
    distributions of the section, maxima and trajectory values by a two-sample Kolmogorov-Smirnov test at
    level ``alpha`` (``scipy.stats.ks_2samp``; the pooled values of a case's realisations);
  - ``status`` always path by path (a path that diverged in one and not in the other is a difference).

``mode="pathwise"`` compares every value path by path (the right test for a deterministic change on a
stable system), ``mode="bitwise"`` asks for equal arrays. The mode and the tolerances are one :class:`Rules`,
checked when it is made.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from packaging.version import InvalidVersion, Version
from scipy import stats

import solvers
from stochgear.analysis.periodicity import classify_many
from stochgear.core.manifest import digest, manifest_digest, package_versions
from stochgear.core.model import Model
from stochgear.core.profile import Profile
from stochgear.core.registry import fold_groups, registered
from stochgear.core.run import FIELDS as RUN_FIELDS
from stochgear.core.run import Run
from stochgear.models import examples
from stochgear.models.gear.forms import MODELS
from stochgear.models.gear.pair import Gear
from stochgear.models.gear.params import GearParams
from stochgear.noise.catalogue import from_description

MODES = ("auto", "pathwise", "bitwise")


@dataclass(frozen=True)
class Rules:
    """How :func:`compare` judges two results (module docstring), each value checked when the rules are made.

    Attributes
    ----------
    mode : {"auto", "pathwise", "bitwise"}
        ``auto``: path by path where the response is periodic, by statistics elsewhere.
    rtol, atol : float
        The path-by-path tolerance, ``|a - b| <= atol + rtol |b|`` (finite, >= 0).
    alpha : float
        Level of the two-sample tests of the distributions, in (0, 1).
    z : float
        Standard errors an estimate may move by (finite, >= 0).
    """

    mode: str = "auto"
    rtol: float = 1e-9
    atol: float = 1e-12
    alpha: float = 1e-3
    z: float = 4.0

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}; got {self.mode!r}")
        for name in ("rtol", "atol", "z"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0; got {value!r}")
        if isinstance(self.alpha, bool) or not (isinstance(self.alpha, (int, float)) and 0 < self.alpha < 1):
            raise ValueError(f"alpha must be in (0, 1); got {self.alpha!r}")


RULE_FIELDS = tuple(f.name for f in dataclasses.fields(Rules))


def folded_rules(rules: Rules, legacy: dict, caller: str) -> Rules:
    """``rules`` with the 0.1 keywords (``mode=``, ``rtol=``, ...) folded in, with a ``DeprecationWarning``
    that names the new call.

    Parameters
    ----------
    rules : Rules
    legacy : dict
        The other keywords the caller was given.
    caller : str
        Its name, for the messages.

    Returns
    -------
    Rules

    Raises
    ------
    TypeError
        For a keyword that is not one of :class:`Rules`' fields.
    ValueError
        For ``rules`` that is not a :class:`Rules`, or a folded value it refuses.
    """
    unknown = sorted(set(legacy) - set(RULE_FIELDS))
    if unknown:
        raise TypeError(f"{caller}() got unexpected keyword arguments {unknown}")
    if not isinstance(rules, Rules):
        raise ValueError(f"rules must be a stochgear.runs.regression.Rules; got {type(rules).__name__}")
    if legacy:
        spelled = ", ".join(f"{k}={v!r}" for k, v in legacy.items())
        warnings.warn(
            f"{caller}({', '.join(f'{k}=' for k in legacy)}) is deprecated and goes in the next release: pass "
            f"rules=Rules({spelled})",
            DeprecationWarning,
            stacklevel=3,
        )
        rules = dataclasses.replace(rules, **legacy)
    return rules


# the inputs that are not an analysis' own options: the system part, the cases and the run
_NOT_OPTIONS = {"system", "values", "value", "run", "parameter"}


#: variables whose values are samples of the response, compared as distributions where it is not periodic
SAMPLE_VARIABLES = ("poincare", "maxima", "section", "x")


#: dimensions whose size follows from the data (the most local maxima on a path), padded to compare
PADDED = ("peak",)


@dataclass(frozen=True)
class Difference:
    """One way two results differ.

    Attributes
    ----------
    case : float, int or None
        The case (eps, or a user system's case coordinate), or ``None`` for the whole result.
    variable : str
    check : str
        ``"layout"``, ``"bitwise"``, ``"pathwise"``, ``"classes"``, ``"lle"``, ``"interval"``,
        ``"distribution"`` or ``"status"``.
    detail : str
    """

    case: float | int | None
    variable: str
    check: str
    detail: str

    def __str__(self) -> str:
        """One line: where, what, why."""
        where = "all cases" if self.case is None else f"case {self.case:g}"
        return f"{where}: {self.variable}: {self.check}: {self.detail}"


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare` found.

    Attributes
    ----------
    mode : str
    regimes : dict
        Case value to ``"periodic"`` (compared path by path) or ``"statistical"``, for ``mode="auto"``.
    differences : list of Difference
    """

    mode: str
    regimes: dict = field(default_factory=dict)
    differences: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether the results agree under the comparison's rules.

        Returns
        -------
        bool
        """
        return not self.differences

    def cases_differing(self) -> list:
        """The cases with a difference, in order (``None`` for a difference of the whole result).

        Returns
        -------
        list
        """
        return sorted({d.case for d in self.differences}, key=lambda c: (c is not None, c if c is not None else 0))

    def __str__(self) -> str:
        """The report: one line per difference, or that the results agree."""
        kinds = sorted(set(self.regimes.values()))
        head = f"compare ({self.mode}" + (f"; cases {', '.join(kinds)}" if kinds else "") + ")"
        if self.ok:
            return f"{head}: the results agree"
        return "\n".join([f"{head}: {len(self.differences)} difference(s)"] + [f"  {d}" for d in self.differences])

    def raise_if_different(self) -> None:
        """Raise ``AssertionError`` with the report when the results differ.

        Raises
        ------
        AssertionError
        """
        if not self.ok:
            raise AssertionError(str(self))


@dataclass(frozen=True)
class Rerun:
    """What :func:`rerun` returns.

    Attributes
    ----------
    result : xarray.Dataset
        The new run.
    bitwise : bool
        Whether its digest equals the stored one.
    comparison : Comparison
    """

    result: xr.Dataset
    bitwise: bool
    comparison: Comparison

    @property
    def ok(self) -> bool:
        """Whether the new run matches: bitwise, or by the comparison's rules.

        Returns
        -------
        bool
        """
        return self.bitwise or self.comparison.ok

    def __str__(self) -> str:
        """The report."""
        if self.bitwise:
            return "rerun: bitwise identical (the digests agree)"
        return "rerun: not bitwise identical\n" + str(self.comparison)


def load_result(result) -> xr.Dataset:
    """A result as a Dataset: given as one, or the path of a NetCDF file.

    Parameters
    ----------
    result : xarray.Dataset, str or Path

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    ValueError
        For a missing or unreadable file.
    """
    if isinstance(result, xr.Dataset):
        return result
    if not isinstance(result, (str, Path)):
        raise ValueError(f"result must be an xarray.Dataset or the path of a NetCDF file; got {type(result).__name__}")
    path = Path(result)
    if not path.is_file():
        raise ValueError(f"result file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path) as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise ValueError(f"result file {str(path)!r} cannot be read as NetCDF: {exc}") from None


def checked_manifest(ds: xr.Dataset) -> dict:
    """The manifest of a result, checked: present, made by this stochgear or an older one, and with a
    digest that matches the stored arrays.

    Parameters and returns as :func:`stochgear.core.manifest.read_manifest`.

    Raises
    ------
    ValueError
        Naming what is wrong: no manifest, not JSON, a newer stochgear, no digest, a digest that does not
        match the arrays (the data were altered after the run).
    """
    if "manifest" not in ds.attrs:
        raise ValueError("the result has no manifest attribute: it was not made by a stochgear analysis")
    try:
        record = json.loads(ds.attrs["manifest"])
    except (TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"the result's manifest is not valid JSON: {exc}") from None
    if not isinstance(record, dict):
        raise ValueError(f"the result's manifest is not a manifest: a JSON {type(record).__name__}, not an object")
    for key, kind in (("analysis", str), ("inputs", dict), ("versions", dict)):
        if not isinstance(record.get(key), kind):
            raise ValueError(
                f"the result's manifest has no {key!r} {'object' if kind is dict else 'name'}: it was not written "
                "by a stochgear analysis, or was edited"
            )
    if "manifest_digest" in record and manifest_digest(record) != record["manifest_digest"]:
        raise ValueError(
            "the result's manifest does not match its own digest: its inputs (or versions) were changed after the "
            "run, so a rerun would not test what ran"
        )
    made = record["versions"].get("stochgear", "0")
    here = package_versions()["stochgear"]
    try:
        made_version = Version(str(made))
    except InvalidVersion:
        raise ValueError(f"the result's manifest gives versions.stochgear {made!r}, which is not a version") from None
    try:
        newer = made_version > Version(here)
    except InvalidVersion:  # this stochgear's own version unknown (not installed as a package): no order to check
        newer = False
    if newer:
        raise ValueError(
            f"the result was made by stochgear {made}, newer than this one ({here}): "
            f"rerun it with stochgear {made} or later"
        )
    if "digest" not in record:
        raise ValueError("the result's manifest has no digest (made before digests were stored): nothing to check")
    if digest(ds) != record["digest"]:
        raise ValueError(
            "the result's arrays do not match the digest in its manifest: the data were changed after the run "
            "(or the manifest was)"
        )
    return record


def _user_system(inputs: dict) -> solvers.System:
    """The user system of a manifest, imported from its recorded path."""
    path = inputs.get("system_path")
    if not path:
        raise ValueError(
            f"the result's system {inputs.get('system')!r} was not importable when it ran (defined in a script "
            "run as __main__ or inside a function): define it at module level to rerun it"
        )
    module_name, _, name = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"the result's system module {module_name!r} cannot be imported: {exc}") from None
    system = getattr(module, name, None)
    if not isinstance(system, solvers.System):
        raise ValueError(f"{path!r} is not a solvers.System (the result's system {inputs.get('system')!r})")
    return system


def call_from_manifest(record: dict) -> tuple:
    """The analysis and its arguments that made a result.

    Parameters
    ----------
    record : dict
        A manifest (:func:`checked_manifest`).

    Returns
    -------
    function : callable
        The analysis (:func:`stochgear.core.registry.registered`).
    args : tuple
        Its positional arguments (the system part and the cases).
    kwargs : dict

    Raises
    ------
    ValueError
        For an analysis that cannot be rerun, an unknown model or noise, a system that cannot be imported.
    """
    if not isinstance(record, dict) or not isinstance(record.get("inputs"), dict):
        raise ValueError("the manifest has no 'inputs' object: it was not written by a stochgear analysis")
    try:
        return _call_from_manifest(record)
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"the manifest's inputs cannot be replayed ({type(exc).__name__}: {exc})") from None


def _call_from_manifest(record: dict) -> tuple:
    analysis = record.get("analysis")
    rerunnable = registered()
    if analysis not in rerunnable:
        raise ValueError(f"rerun takes the results of {', '.join(rerunnable)}; this one is from {analysis!r}")
    entry = rerunnable[analysis]
    inputs = migrated(analysis, record["inputs"])
    if entry.replay is not None:
        inputs = entry.replay(inputs)
    accepted = inspect.signature(entry.function).parameters
    system, values = _system_from_inputs(inputs)
    kwargs = {}
    if "run" in accepted:
        # a manifest without a compile mode was run optimised, whatever STOCHGEAR_COMPILE says here
        run = {k: inputs[k] for k in RUN_FIELDS if k in inputs} | {"compile": inputs.get("compile", "optimised")}
        kwargs["run"] = Run(**run | {"noise": from_description(inputs.get("noise"))})
    if "parameter" in accepted and inputs.get("parameter") is not None:
        kwargs["parameter"] = inputs["parameter"]
    own = {k: v for k, v in inputs.items() if k in accepted and k not in _NOT_OPTIONS}
    kwargs |= fold_groups(entry, own | {k: v for k, v in inputs.items() if k in entry.grouped})
    args = (system,)
    if "values" in accepted:
        args += (values,)
    elif "value" in accepted:
        args += (None if values is None else float(np.ravel(values)[0]),)
    return entry.function, args, kwargs


def _system_from_inputs(inputs: dict) -> tuple:
    """The model and the case values a manifest's inputs describe: a user system imported from its module
    (``system_path``), or the gear from its parameters, form and initial states."""
    if "system" in inputs:
        model = Model(
            _user_system(inputs),
            params=np.asarray(inputs["params"], dtype=float),
            constants=tuple(inputs["constants"]),
            period=inputs["period"],
            x0=_one_row_if_equal(np.asarray(inputs["x0"], dtype=float)),
            response=inputs.get("response", 0),
        )
        return model, inputs.get("values")
    names = {m.name: key for key, m in MODELS.items()}
    model, speed = inputs.get("model"), inputs.get("speed")
    if speed is not None:  # a driven form: its phase form with the profile
        if "times" not in speed:
            raise ValueError(f"the manifest's speed is a compiled function ({speed}): no rerun can rebuild it")
        model, speed = str(model).replace("-driven", "-phase"), Profile.table(speed["times"], speed["values"])
    if model not in names:
        raise ValueError(f"the manifest's model {inputs.get('model')!r} is not one of {sorted(names)}")
    x0 = inputs.get("x0")
    gear = Gear(
        GearParams(**inputs["params"]),
        model=names[model],
        x0=None if x0 is None else _one_row_if_equal(np.asarray(x0, dtype=float)),
        speed=speed,
    )
    return gear, None if inputs.get("eps") is None else np.asarray(inputs["eps"], dtype=float)


def _one_row_if_equal(x0: np.ndarray) -> np.ndarray:
    """Initial states (n, dim) that are all one state as that state (dim,), so that a problem of other cases
    (an analysis run case by case) takes them too; the same bits either way."""
    if x0.ndim == 2 and x0.shape[0] > 1 and np.all(x0 == x0[:1]):
        return x0[0]
    return x0


def migrated(analysis: str, inputs: dict) -> dict:
    """A manifest's inputs as this release writes them.

    The manifests of stochgear 0.1 differ in three ways, each undone here:

    * a deterministic run's noise named the gear's ``eps`` as its target (noise models have no default
      target now, and a deterministic one none);
    * the example systems lived in ``stochgear.examples`` (now :mod:`stochgear.models.examples`);
    * a continuation of a user system stored its parameters as one row (``params`` (n_params,)), the system's
      name as ``model``, and neither ``system_path`` nor ``x0``: the example systems are found by name, and
      start from their factory's default state (:func:`stochgear.models.examples.duffing`, ...).

    Parameters
    ----------
    analysis : str
    inputs : dict

    Returns
    -------
    dict
        A new dict.
    """
    out = dict(inputs)
    noise = out.get("noise")
    if isinstance(noise, dict) and noise.get("model") == "Deterministic":
        out["noise"] = {"model": "Deterministic"}
    path = out.get("system_path")
    if isinstance(path, str) and path.startswith("stochgear.examples:"):
        out["system_path"] = "stochgear.models.examples:" + path.partition(":")[2]
    if analysis == "continuation" and "system" in out and "system_path" not in out:
        params = np.asarray(out["params"], dtype=float)
        out["params"] = params[None, :].tolist() if params.ndim == 1 else params.tolist()
        if out.get("model") == out["system"]:
            del out["model"]
        out["system_path"] = _example_path(out["system"])
        out.setdefault("response", 0)
        if "x0" not in out and out["system_path"] is not None:  # the example's default start, unrecorded then
            factory = getattr(examples, out["system"], None)
            if callable(factory):
                out["x0"] = np.asarray(factory().x0, dtype=float).tolist()
    return out


def _example_path(name: str) -> str | None:
    """The ``module:NAME`` of the example system called ``name``, or ``None``."""
    for attr, value in vars(examples).items():
        if isinstance(value, solvers.System) and value.name == name and not attr.startswith("_"):
            return f"stochgear.models.examples:{attr}"
    return None


def rerun(result, *, rules: Rules = Rules(), **legacy) -> Rerun:
    """Run a result again from its manifest and compare.

    Parameters
    ----------
    result : xarray.Dataset, str or Path
        A result of an analysis that stamps a manifest (:func:`stochgear.core.registry.registered`), or its
        NetCDF file (a sweep store's chunk file, which keeps some of the diagram's variables, is compared
        on those).
    rules : Rules
        How the new result is compared when it is not bitwise the stored one (:func:`compare`).
    **legacy
        The 0.1 keywords ``mode``, ``rtol``, ``atol``, ``alpha``, ``z``, for one release
        (:func:`folded_rules`).

    Returns
    -------
    Rerun

    Raises
    ------
    ValueError
        When the result cannot be rerun (:func:`checked_manifest`, :func:`call_from_manifest`).
    """
    rules = folded_rules(rules, legacy, "rerun")
    ds = load_result(result)
    record = checked_manifest(ds)
    function, args, kwargs = call_from_manifest(record)
    new = function(*args, **kwargs)
    again = json.loads(new.attrs["manifest"])
    old, now = migrated(record["analysis"], record["inputs"]), again["inputs"]
    changed = sorted(k for k in old if now.get(k) != old[k])  # what the manifest holds; newer keys are defaults
    if changed:
        raise ValueError(f"the rerun's inputs differ from the manifest's in {changed}: the manifest cannot be replayed")
    kept = list(ds.data_vars)
    if set(kept) < set(new.data_vars):  # a result stored with some of its variables (a sweep's chunk)
        new = new[kept]
    bitwise = digest(new) == record["digest"]
    comparison = Comparison(rules.mode) if bitwise else compare(ds, new, rules=rules)
    return Rerun(new, bitwise, comparison)


def rerun_store(store, *, rules: Rules = Rules(), **legacy) -> dict:
    """Rerun every chunk of a sweep store (each is a diagram of its own, with its manifest).

    Parameters
    ----------
    store : str or Path
        A sweep's folder (``index.json``, ``chunks/``).
    rules, **legacy
        As :func:`rerun` takes them.

    Returns
    -------
    dict of str to Rerun
        By chunk file name, in name order.

    Raises
    ------
    ValueError
        For a folder that is not a store, or a chunk that cannot be rerun.
    """
    rules = folded_rules(rules, legacy, "rerun_store")
    folder = Path(store)
    chunks = sorted((folder / "chunks").glob("*.nc"))
    if not (folder / "index.json").is_file() or not chunks:
        raise ValueError(f"{str(folder)!r} is not a sweep store with finished chunks (index.json, chunks/*.nc)")
    out = {}
    for path in chunks:
        try:
            out[path.name] = rerun(path, rules=rules)
        except ValueError as exc:
            raise ValueError(f"chunk {path.name}: {exc}") from None
    return out


def _case_dim(ds: xr.Dataset) -> str | None:
    """The case dimension of a result (``eps``, a swept parameter or ``case``): the first dimension of its
    ``status``."""
    return ds["status"].dims[0] if "status" in ds and ds["status"].ndim >= 1 else None


def _padded(a: xr.Dataset, b: xr.Dataset) -> tuple[xr.Dataset, xr.Dataset]:
    """Both results with their data-dependent dimensions (:data:`PADDED`) at the larger size, NaN-padded."""
    for dim in PADDED:
        if dim in a.dims and dim in b.dims and a.sizes[dim] != b.sizes[dim]:
            n = max(a.sizes[dim], b.sizes[dim])
            a, b = (ds.pad({dim: (0, n - ds.sizes[dim])}) if ds.sizes[dim] < n else ds for ds in (a, b))
    return a, b


def _layout(a: xr.Dataset, b: xr.Dataset) -> list[Difference]:
    """Differences of variables, dimensions and coordinates (nothing else can be compared then)."""
    out = []
    missing = sorted(set(a.data_vars) ^ set(b.data_vars))
    if missing:
        out.append(Difference(None, ", ".join(missing), "layout", "in one result only"))
    for name in sorted(set(a.data_vars) & set(b.data_vars)):
        if a[name].dims != b[name].dims or a[name].shape != b[name].shape:
            out.append(Difference(None, name, "layout", f"dims {a[name].sizes} against {b[name].sizes}"))
    for name in sorted(set(a.coords) & set(b.coords)):
        if a[name].shape != b[name].shape or not _same(a[name].values, b[name].values, 0.0, 0.0).all():
            out.append(Difference(None, name, "layout", "the coordinate's values differ"))
    return out


def _same(x: np.ndarray, y: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    """Elementwise agreement: numbers within ``atol + rtol |y|`` (NaN equal to NaN), anything else equal."""
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype.kind in "fc" or y.dtype.kind in "fc":
        return np.isclose(x.astype(float), y.astype(float), rtol=rtol, atol=atol, equal_nan=True)
    return np.asarray(x == y)


def _regimes(a: xr.Dataset, b: xr.Dataset, case: str) -> np.ndarray:
    """Per case, whether the response is periodic on every path of both results."""

    def periodic(ds):
        if "periodicity" in ds:
            labels = ds["periodicity"].values
        elif "section" in ds and ds["section"].ndim >= 3:
            section = ds["section"].values
            section = section[..., None] if ds["section"].ndim == 3 else section
            labels = classify_many(section)[0]
        else:
            return np.zeros(ds.sizes[case], dtype=bool)
        flags = np.char.startswith(np.asarray(labels, dtype=str), "period-")
        return flags.reshape(flags.shape[0], -1).all(axis=1)

    return periodic(a) & periodic(b)


def _pathwise(a, b, names, case, cases, rtol, atol, check="pathwise") -> list[Difference]:
    out = []
    for name in names:
        x, y = a[name], b[name]
        agree = _same(x.values, y.values, rtol, atol)
        if case in x.dims:
            by_case = np.moveaxis(agree, x.dims.index(case), 0).reshape(x.sizes[case], -1).all(axis=1)
            for i in np.flatnonzero(~by_case & cases):
                worst = _worst(x.isel({case: i}).values, y.isel({case: i}).values)
                out.append(Difference(a[case].values[i].item(), name, check, worst))
        elif not agree.all():
            out.append(Difference(None, name, check, _worst(x.values, y.values)))
    return out


def _worst(x, y) -> str:
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype.kind in "fc" and y.dtype.kind in "fc":
        with np.errstate(invalid="ignore"):
            d = np.abs(x.astype(float) - y.astype(float))
        nan_mismatch = int((np.isnan(x) != np.isnan(y)).sum())
        top = float(np.nanmax(d)) if np.isfinite(d).any() else float("nan")
        return f"largest difference {top:.3g}" + (f", NaN in one only at {nan_mismatch}" if nan_mismatch else "")
    n = int((x != y).sum())
    return f"{n} of {x.size} values differ"


def _statistical(a, b, case, cases, alpha, z) -> list[Difference]:
    """The checks of the non-periodic cases (module docstring)."""
    out = []
    values = a[case].values
    for i in np.flatnonzero(cases):
        c = values[i].item()
        pick = {case: i}
        if "periodicity" in a:
            sa, sb = set(a["periodicity"].isel(pick).values.ravel()), set(b["periodicity"].isel(pick).values.ravel())
            if sa != sb:
                out.append(Difference(c, "periodicity", "classes", f"{sorted(sa)} against {sorted(sb)}"))
        for name in a.data_vars:
            if name.endswith("_stderr") or case not in a[name].dims:
                continue
            error = f"{name}_stderr"
            if error in a and a[error].dims == a[name].dims:
                x, y = a[name].isel(pick).values, b[name].isel(pick).values
                se = np.hypot(a[error].isel(pick).values, b[error].isel(pick).values)
                with np.errstate(invalid="ignore"):
                    bad = np.abs(x - y) > z * se
                bad &= np.isfinite(x) & np.isfinite(y)
                if bad.any():
                    k = np.unravel_index(np.argmax(np.where(bad, np.abs(x - y) / np.maximum(se, 1e-300), 0)), x.shape)
                    out.append(
                        Difference(
                            c,
                            name,
                            "lle" if name == "lle" else "interval",
                            f"{int(bad.sum())} estimate(s) apart by more than {z:g} standard errors "
                            f"(worst {float(x[k]):.4g} against {float(y[k]):.4g}, s.e. {float(se[k]):.2g})",
                        )
                    )
        for name in SAMPLE_VARIABLES:
            if name not in a or case not in a[name].dims:
                continue
            x, y = a[name].isel(pick).values.ravel(), b[name].isel(pick).values.ravel()
            x, y = x[np.isfinite(x)], y[np.isfinite(y)]
            if min(x.size, y.size) < 8:
                continue
            test = stats.ks_2samp(x, y)
            if test.pvalue < alpha:
                out.append(
                    Difference(
                        c, name, "distribution", f"two-sample KS p = {test.pvalue:.2g} < {alpha:g} ({x.size} values)"
                    )
                )
    return out


def compare(reference: xr.Dataset, result: xr.Dataset, *, rules: Rules = Rules(), **legacy) -> Comparison:
    """Compare two results of the same analysis case by case (module docstring: the rules).

    Parameters
    ----------
    reference, result : xarray.Dataset
        Results with the same variables and coordinates.
    rules : Rules
        The mode and the tolerances.
    **legacy
        The 0.1 keywords ``mode``, ``rtol``, ``atol``, ``alpha``, ``z``, for one release
        (:func:`folded_rules`).

    Returns
    -------
    Comparison
    """
    rules = folded_rules(rules, legacy, "compare")
    mode, rtol, atol = rules.mode, rules.rtol, rules.atol
    reference, result = _padded(load_result(reference), load_result(result))
    layout = _layout(reference, result)
    if layout:
        return Comparison(mode, differences=layout)
    case = _case_dim(reference)
    names = sorted(reference.data_vars)
    if mode != "auto" or case is None:
        tol = (0.0, 0.0) if mode == "bitwise" else (rtol, atol)
        n = reference.sizes[case] if case is not None else 0
        return Comparison(mode, differences=_pathwise(reference, result, names, case, np.ones(n, bool), *tol, mode))
    periodic = _regimes(reference, result, case)
    values = reference[case].values
    regimes = {values[i].item(): "periodic" if periodic[i] else "statistical" for i in range(values.size)}
    differences = _pathwise(reference, result, names, case, periodic, rtol, atol)
    differences += _pathwise(reference, result, ["status"], case, ~periodic, 0.0, 0.0, "status")
    differences += _statistical(reference, result, case, ~periodic, rules.alpha, rules.z)
    differences.sort(key=lambda d: (d.case is not None, d.case if d.case is not None else 0, d.variable))
    return Comparison(mode, regimes, differences)
