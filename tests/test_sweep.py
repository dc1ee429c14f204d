"""Chunked sweeps: bitwise the one-call diagram, on a Dask cluster, resumed after SIGKILL, guarded stores."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import stochgear as sg
from stochgear.core.status import status_counts
from stochgear.noise.readings import ConstantSample, WhiteNoise
from stochgear.runs.regression import rerun_store
from stochgear.runs.store import StoreMismatch, SweepStore
from stochgear.runs.sweep import PATH_VARIABLES, SweepConfig, run_sweep

SMALL = dict(
    eps=np.linspace(0.3, 0.62, 5),
    sigmas=(0.0, 0.03),
    readings=("constant", "per-cycle"),
    realisations=3,
    transient=20,
    record=20,
    lyapunov=True,
    seed=7,
)


def test_chunks_are_bitwise_the_one_call_diagram():
    # 5 eps x 3 realisations cut 2 x 2: uneven blocks, one of a single path
    run = run_sweep(SweepConfig(**SMALL, eps_chunk=2, realisation_chunk=2))
    assert len(run.computed) == 2 * 2 * 3 * 2 and not run.reused
    cfg = SweepConfig(**SMALL)
    for name in SMALL["readings"]:
        for sigma in SMALL["sigmas"]:
            ref = sg.bifurcation(
                sg.GearParams(),
                SMALL["eps"],
                transient=20,
                record=20,
                lyapunov=True,
                run=sg.Run(noise=cfg.noise(name, sigma), realisations=3, seed=7),
            )
            got = run.dataset.sel(reading=name, sigma=sigma)
            for var in PATH_VARIABLES + ("lle_mean", "lle_ci_low", "lle_ci_high"):
                want = ref[var].values
                have = got[var].values[..., : want.shape[-1]] if var == "maxima" else got[var].values
                assert np.array_equal(have, want, equal_nan=want.dtype.kind == "f"), (name, sigma, var)
            assert np.all(np.isnan(got.maxima.values[..., ref.sizes["peak"] :]))
    assert run.status_counts == status_counts(run.dataset.status) and run.flagged == 0


# several noises at once: the constant sample on eps with a white torque fluctuation (the kernel of the
# combined-noise analyses check)
COMBINED = dict(SMALL, sigmas=(0.03,), readings=("constant+white@FT=0.02",), lyapunov=False)


def test_a_combined_reading_sweeps_in_chunks_bitwise_the_one_call_diagram():
    run = run_sweep(SweepConfig(**COMBINED, eps_chunk=2, realisation_chunk=2))
    noise = [ConstantSample(0.03, target="eps"), WhiteNoise.matched(0.02, sg.GearParams().period, target="FT")]
    ref = sg.bifurcation(
        sg.GearParams(), SMALL["eps"], transient=20, record=20, run=sg.Run(noise=noise, realisations=3, seed=7)
    )
    got = run.dataset.sel(reading=COMBINED["readings"][0], sigma=0.03)
    for var in PATH_VARIABLES:
        if var in ref:
            want = ref[var].values
            have = got[var].values[..., : want.shape[-1]] if var == "maxima" else got[var].values
            assert np.array_equal(have, want, equal_nan=want.dtype.kind == "f"), var
    with pytest.raises(ValueError, match="two noise models on one target"):
        SweepConfig(**dict(COMBINED, readings=("constant+white",)))
    with pytest.raises(ValueError, match="reading must be one of"):
        SweepConfig(**dict(COMBINED, readings=("constant+pink@FT",)))


def test_a_dask_local_cluster_of_two_processes_gives_the_local_result_bitwise():
    distributed = pytest.importorskip("distributed")
    configs = [SweepConfig(**SMALL, eps_chunk=2, realisation_chunk=2)]
    configs.append(SweepConfig(**COMBINED, eps_chunk=2, realisation_chunk=2))  # several noises at once
    local = [run_sweep(cfg) for cfg in configs]
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        with distributed.get_task_stream(client) as stream:
            remote = [run_sweep(cfg, client=client) for cfg in configs]
        workers = {task["worker"] for task in stream.data}
    assert len(workers) == 2  # both processes computed chunks
    for there, here in zip(remote, local):
        assert sorted(there.computed) == sorted(here.computed)
        xr.testing.assert_identical(there.dataset, here.dataset)
        for var in there.dataset.data_vars:
            a, b = there.dataset[var].values, here.dataset[var].values
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), var


# 8 chunks of 32 paths x 1230 periods: about 0.4 s each, so the kill lands mid-run
KILL_ARGS = [
    "sweep",
    "--eps",
    "0.3",
    "0.6",
    "16",
    "--sigmas",
    "0.02",
    "0.04",
    "--readings",
    "constant",
    "--realisations",
    "8",
    "--transient",
    "1200",
    "--record",
    "30",
    "--eps-chunk",
    "4",
    "--realisation-chunk",
    "8",
    "--seed",
    "3",
    "--no-progress",
]


def test_a_sweep_killed_mid_run_resumes_without_recomputing_and_matches_an_uninterrupted_run(tmp_path):
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "stochgear.cli", *KILL_ARGS, "--out", str(store)]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    chunks = store / "chunks"
    deadline = time.time() + 600
    while proc.poll() is None and time.time() < deadline and len(list(chunks.glob("*.nc"))) < 3:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in chunks.glob("*.nc")}
    total = len(json.loads((store / "index.json").read_text())["chunks"])
    assert 3 <= len(before) < total and not (store / "sweep.nc").exists()

    again = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    computed, reused = map(int, re.search(r"chunks: (\d+) computed, (\d+) reused", again.stdout).groups())
    assert (computed, reused) == (total - len(before), len(before))
    for p in chunks.glob("*.nc"):  # the chunks finished before the kill are the same files, untouched
        if p.name in before:
            assert (p.stat().st_ino, p.stat().st_mtime_ns) == before[p.name]
    assert not list(chunks.glob(".*.partial"))

    cfg = SweepConfig(
        eps=np.linspace(0.3, 0.6, 16),
        sigmas=(0.02, 0.04),
        readings=("constant",),
        realisations=8,
        transient=1200,
        record=30,
        eps_chunk=4,
        realisation_chunk=8,
        seed=3,
    )
    assert cfg.hash == json.loads((store / "index.json").read_text())["hash"]
    uninterrupted = run_sweep(cfg).dataset
    with xr.open_dataset(store / "sweep.nc") as resumed:
        xr.testing.assert_identical(resumed.load(), uninterrupted)
    # each chunk is a result of its own: the store's chunks rerun from their manifests, bitwise
    assert all(again.bitwise for again in rerun_store(store).values())


def test_a_store_refuses_another_configuration_and_foreign_chunks(tmp_path):
    cfg = SweepConfig(**{**SMALL, "readings": ("constant",), "sigmas": (0.03,)}, eps_chunk=5, realisation_chunk=3)
    stored = run_sweep(cfg, tmp_path / "s")
    assert stored.dataset.poincare.chunks is not None  # sweep.nc opened lazily, not loaded
    index = (tmp_path / "s" / "index.json").read_text()
    other = SweepConfig(
        **{**SMALL, "readings": ("constant",), "sigmas": (0.03,), "seed": 8}, eps_chunk=5, realisation_chunk=3
    )
    with pytest.raises(StoreMismatch, match=r"seed: 7 in the store, 8 now"):
        run_sweep(other, tmp_path / "s")
    assert (tmp_path / "s" / "index.json").read_text() == index  # nothing overwritten
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "notes.txt").write_text("x")
    with pytest.raises(ValueError, match="store must be a new or empty folder"):
        run_sweep(cfg, tmp_path / "plain")
    # a chunk file copied in from another sweep's store is caught when read
    run_sweep(other, tmp_path / "o")
    key = cfg.chunks()[0].key
    (tmp_path / "s" / "sweep.nc").unlink()
    os.replace(tmp_path / "o" / "chunks" / f"{key}.nc", tmp_path / "s" / "chunks" / f"{key}.nc")
    with pytest.raises(StoreMismatch, match="belongs to another sweep"):
        SweepStore(tmp_path / "s", cfg).read_chunk(cfg.chunks()[0])


def test_flagged_paths_are_counted_and_nan_and_the_others_untouched():
    base = dict(
        eps=np.linspace(0.1, 0.8, 8),
        sigmas=(0.05,),
        readings=("constant",),
        realisations=3,
        transient=20,
        record=20,
        lyapunov=True,
        eps_chunk=4,
        realisation_chunk=2,
    )
    free = run_sweep(SweepConfig(**base)).dataset
    run = run_sweep(SweepConfig(**base, bound=1.05))
    ds = run.dataset
    bad = ds.status.values != 0
    assert 0 < bad.sum() < bad.size
    assert run.status_counts["beyond_bound"] == bad.sum() == run.flagged
    assert run.status_counts["ok"] == (~bad).sum()
    peaks = min(ds.sizes["peak"], free.sizes["peak"])
    for var in ("poincare", "maxima", "final_state", "lle", "lle_stderr", "zero_one_K"):
        v, w = (d[var].isel(peak=slice(0, peaks)) if var == "maxima" else d[var] for d in (ds, free))
        v, w = (x.values.reshape(bad.shape + (-1,)) for x in (v, w))
        assert np.all(np.isnan(v[bad])), var
        if var != "maxima":
            assert np.all(np.isfinite(v[~bad])), var
        # a path the bound did not stop is the path of the run without it
        assert np.array_equal(v[~bad], w[~bad], equal_nan=True), var
    assert set(ds.periodicity.values[bad]) == {"diverged"}


def test_scaling_experiment_quick(capsys, monkeypatch):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "experiments" / "scaling.py"
    monkeypatch.syspath_prepend(str(path.parent))  # as `python experiments/scaling.py` runs it: record.py beside it
    spec = importlib.util.spec_from_file_location("scaling", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(["--quick"])
    assert result["identical"]  # 1 worker, 2 workers and this process: the same bits
    # the projection is T(N) = setup + work / (N E), E = 1 at one worker and the measured T1 / (2 T2) beyond;
    # recomputed here from the measured walls (the timings themselves are not asserted: the machine is shared)
    assert result["efficiency"] == pytest.approx(result["one"] / (2 * result["two"]))
    for n, hours in result["projection_hours"].items():
        e = 1.0 if n == 1 else result["efficiency"]
        assert hours == pytest.approx((result["setup_s"] + result["work_s"] / (n * e)) / 3600)
    assert result["setup_s"] >= result["compile_s"] > 0  # compiled once, then loaded by each worker
    beyond_one = [result["projection_hours"][n] for n in sorted(result["projection_hours"]) if n > 1]
    assert all(h > 0 for h in beyond_one) and beyond_one == sorted(beyond_one, reverse=True)
    assert "parallel efficiency" in capsys.readouterr().out
