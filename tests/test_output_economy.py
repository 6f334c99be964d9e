"""What a run stores: solver.precision float32 halves trajectory.npz and changes no reported number
beyond what float32 can carry."""
import json

import numpy as np
import pytest

from pipeline.stages import run_analyze, run_simulate
from pipeline.stages.analyze import load_run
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


def test_a_signal_float32_cannot_hold_is_stored_as_float64():
    assert stored(np.array([1.0, 1e300]), "float32").dtype == np.float64
    assert stored(np.array([1.0, np.inf]), "float32").dtype == np.float32     # inf stays inf
    kept = np.arange(3.0)
    assert stored(kept, "float64") is kept                                  # no copy
