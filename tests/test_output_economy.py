"""What a run stores: solver.precision float32 halves trajectory.npz and changes no reported number
beyond what float32 can carry."""
import json
import tracemalloc

import numpy as np
import pytest

from pipeline.simulation import BYTES_PER_SAMPLE, RESIDUAL_BLOCK, RESIDUAL_BLOCK_BYTES, working_memory_mb
from pipeline.stages import run_analyze, run_simulate
from pipeline.stages.common import load_run
from pipeline.stages.report import planned_figures
from pipeline.stages.simulate import stored

from conftest import make_scene


def test_float32_storage_halves_the_trajectory_and_keeps_the_analysis(tmp_path):
    summaries = {}
    for precision in ("float64", "float32"):
        out = tmp_path / precision
        run_simulate(make_scene("steel", t_end=6.0, solver={"precision": precision}), out)
        summaries[precision] = run_analyze(out)
        with np.load(out / "trajectory.npz") as npz:
            assert npz["t"].dtype == np.float64 and npz["w1"].dtype == np.dtype(precision)
        signals, _ = load_run(out)
        assert all(values.dtype == np.float64 for values in signals.values())   # the stages read float64
    size = {p: (tmp_path / p / "trajectory.npz").stat().st_size for p in summaries}
    assert 0.5 < size["float32"] / size["float64"] < 0.56
    wide, narrow = summaries["float64"], summaries["float32"]
    for block, key in (("forced", "ratio_psidot_median"), ("forced", "correlation_psidot"), ("natural", "hz"),
                       ("natural", "hz_err"), ("contact", "min_normal_N")):
        assert narrow[block][key] == pytest.approx(wide[block][key], rel=1e-4), (block, key)
    record = json.loads((tmp_path / "float32" / "run.json").read_text())
    assert record["scene"]["solver"]["precision"] == "float32"
    assert record["stored"]["t"] == "float64" and record["stored"]["Fz"] == "float32"


def test_a_store_list_keeps_what_it_names_and_the_same_analysis(tmp_path):
    """solver.store: trajectory.npz holds t and the named signals, the analysis that reads them reports
    the same numbers as from every signal, and the report plans only the figures it can draw."""
    keep = ["w1", "theta", "phidot", "psidot", "Fx", "Fy", "Fz"]
    summaries = {}
    for name, store in (("all", None), ("some", keep)):
        out = tmp_path / name
        run_simulate(make_scene("steel", t_end=6.0, analysis=["forced", "contact", "rise_fit"],
                                solver={"store": store}), out)
        summaries[name] = run_analyze(out)
    with np.load(tmp_path / "some" / "trajectory.npz") as npz:
        assert sorted(npz.files) == sorted(["t", *keep])
    size = {name: (tmp_path / name / "trajectory.npz").stat().st_size for name in summaries}
    assert size["some"] / size["all"] < 0.5                       # 8 of the 17 signals
    for block, key in (("forced", "ratio_psidot_median"), ("forced", "correlation_psidot"),
                       ("contact", "min_normal_N"), ("rise_fit", "n")):
        assert summaries["some"][block][key] == summaries["all"][block][key], (block, key)
    planned = {name for name, _ in planned_figures(tmp_path / "some")}
    assert {"w1.png", "normal.png", "spectrogram_Fz.png", "contact.png"} <= planned
    assert not planned & {"energy.png", "path.png"}
    assert {"energy.png", "path.png"} <= {name for name, _ in planned_figures(tmp_path / "all")}


def test_a_signal_float32_cannot_hold_is_stored_as_float64():
    assert stored(np.array([1.0, 1e300]), "float32").dtype == np.float64
    assert stored(np.array([1.0, np.inf]), "float32").dtype == np.float32     # inf stays inf
    kept = np.arange(3.0)
    assert stored(kept, "float64") is kept                                  # no copy


def test_the_working_memory_estimate_bounds_what_a_run_takes(tmp_path):
    """The estimate the memory cap is checked against holds the stage's tracemalloc peak, and a run
    keeps near what it stores (the constraint checks are formed a block at a time)."""
    scene = make_scene(t_end=0.5, solver={"fs": 400_000.0})
    run_simulate(make_scene(t_end=0.01), tmp_path / "warm")            # compile or load outside the count
    tracemalloc.start()
    try:
        record = run_simulate(scene, tmp_path / "run")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    n = record["n_samples"]
    assert n == 200_001
    assert peak < working_memory_mb(scene, 400_000.0) * 1e6
    assert peak < n * BYTES_PER_SAMPLE + RESIDUAL_BLOCK * RESIDUAL_BLOCK_BYTES
    per_sample = (peak - RESIDUAL_BLOCK * RESIDUAL_BLOCK_BYTES) / n
    assert per_sample < 3 * 17 * 8            # within a few times the 17 float64 signals it stores
