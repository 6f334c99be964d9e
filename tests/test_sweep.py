"""Parameter sweeps: local processes, a local Dask cluster, YAML specs, bad specs."""
import csv
import math
import time

import numpy as np
import pytest

from pipeline.scene import SceneError
from pipeline.studies.sweep import plan_sweep, run_sweep

from conftest import make_scene

NUMERIC = ["slip_onset_0.2", "forced_ratio_median", "natural_hz", "t_stop", "run.steps"]


def grid_spec():
    base = make_scene("base", t_end=9.0, solver={"fs": 500}).to_dict()
    return {"base": base, "grid": {"disk.E": [96.5e9, 193e9], "initial.theta_deg": [18, 22]},
            "outputs": ["slip_onset_0.2", "forced_ratio_median", "natural_hz", "stop_reason", "t_stop", "run.steps"]}


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    messages = []
    table = run_sweep(grid_spec(), out=out, workers=2, progress=messages.append)
    return table, out, messages


def test_local_sweep_table(local):
    table, out, messages = local
    assert len(table) == 4
    assert table.names[:4] == ["index", "scene", "disk.E", "initial.theta_deg"]
    assert table.names[-2:] == ["error", "skipped"] and all(e is None for e in table.columns["error"])
    assert list(table["disk.E"]) == [96.5e9, 96.5e9, 193e9, 193e9]          # first axis slowest
    assert list(table["initial.theta_deg"]) == [18, 22, 18, 22]
    for name in NUMERIC:
        assert np.all(np.isfinite(table[name])), name
    assert set(table["stop_reason"]) == {"t_end"} and np.all(table["t_stop"] == 9.0)
    # the bending mode scales as sqrt(E), the forced frequency ratio does not depend on E
    nat = table["natural_hz"]
    assert nat[2] / nat[0] == pytest.approx(math.sqrt(2), rel=5e-3)
    assert 0.7 < np.min(table["forced_ratio_median"]) < np.max(table["forced_ratio_median"]) < 0.9
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and list(rows[0]) == table.names
    assert float(rows[3]["natural_hz"]) == table["natural_hz"][3]
    assert (out / "sweep.png").stat().st_size > 1000 and (out / "sweep.json").is_file()
    assert any("4/4" in m for m in messages)


def test_dask_cluster_gives_the_same_numbers(local):
    distributed = pytest.importorskip("dask.distributed")
    table, _, _ = local
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = run_sweep(grid_spec(), scheduler=cluster.scheduler_address)
    assert remote.meta["executor"]["kind"] == "dask"
    assert remote.names == table.names and len(remote) == 4
    for name in NUMERIC:
        np.testing.assert_allclose(remote[name], table[name], rtol=1e-12, atol=0)
    assert list(remote["stop_reason"]) == list(table["stop_reason"])


def test_yaml_random_spec_in_process(tmp_path):
    spec = tmp_path / "spec.yaml"
    params = tmp_path / "scenes.yaml"
    spec.write_text(
        "base: pseudosteady\n"
        f"params: {params}\n"
        "set: {t_end: 0.5, solver.fs: 500}\n"
        "random:\n  n: 3\n  seed: 4\n  ranges:\n"
        "    disk.E: [1e9, 1e11, log]\n    initial.theta_deg: [10, 30]\n    dissipation.d[0]: [0, 30]\n"
        "    model: {choice: [flexible, rigid]}\n"
        "outputs: [stop_reason, t_stop, steps, energy_budget_error]\n")
    params.write_text("scenes:\n  pseudosteady:\n" + "".join(
        f"    {line}\n" for line in [
            "disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}", "dissipation: {d: [30, 3, 0], beta: 100}",
            "initial: {kind: pseudosteady, theta_deg: 20, b: 0.0, P: [1.0, 1.0]}", "t_end: 16"]))
    table = run_sweep(spec, workers=1)
    again = run_sweep(spec, workers=1)
    assert len(table) == 3 and table.meta["kind"] == "random"
    E = table["disk.E"]
    assert np.all((E >= 1e9) & (E <= 1e11)) and len(set(E)) == 3
    assert set(table["model"]) <= {"flexible", "rigid"}
    assert np.all(table["t_stop"] == 0.5) and np.all(table["energy_budget_error"] < 1e-8)
    assert np.all((table["dissipation.d[0]"] >= 0) & (table["dissipation.d[0]"] <= 30))
    np.testing.assert_array_equal(table["disk.E"], again["disk.E"])      # seeded


@pytest.mark.parametrize("change, field", [
    ({"grid": {"disk.E": [1e9, -5.0]}}, "grid.disk.E[1]"),
    ({"grid": {"disk.Ee": [1e9]}}, "grid.disk.Ee[0]"),
    ({"grid": {"disk.E": []}}, "grid.disk.E"),
    ({"grid": {"disk.E": [1e9]}, "random": {"n": 2, "ranges": {"disk.E": [1, 2]}}}, "grid"),
    ({"grid": None, "random": {"n": 0, "ranges": {"disk.E": [1, 2]}}}, "random.n"),
    ({"grid": None, "random": {"n": 2, "ranges": {"disk.E": [0, 2, "log"]}}}, "random.ranges.disk.E"),
    ({"outputs": ["natural_hz", "natral_hz"]}, "outputs[1]"),
    ({"outputs": ["slip_onset_x"]}, "outputs[0]"),
    ({"base": "no_such_scene"}, "base"),
    ({"fs": -1}, "fs"),
    ({"set": {"t_end": -1}}, "set.t_end"),
    ({"gird": {}}, "gird"),
    ({"grid": {"disk.E": [1e9] * 1000, "initial.theta_deg": [20] * 1000}}, "grid"),       # 10^6 combinations
    ({"grid": None, "random": {"n": 10 ** 9, "ranges": {"disk.E": [1e9, 2e9]}}}, "random.n"),
])
def test_bad_spec_names_the_field(change, field):
    spec = {**grid_spec(), **change}
    spec = {k: v for k, v in spec.items() if v is not None}
    with pytest.raises(SceneError) as info:
        plan_sweep(spec)
    assert str(info.value).startswith(field + ":") or f" {field}:" in str(info.value), str(info.value)


def test_an_analysis_a_scene_cannot_give_is_skipped_with_its_reason():
    base = make_scene("short", t_end=0.02).to_dict()
    table = run_sweep({"base": base, "grid": {"disk.E": [1e9, 1e11]},
                       "outputs": ["natural_hz", "min_normal_N", "stop_reason"]}, workers=1)
    assert np.all(np.isnan(table["natural_hz"])) and np.all(table["min_normal_N"] > 0)
    assert all(e is None for e in table.columns["error"])
    assert all(s.startswith("natural: ") for s in table.columns["skipped"])


def test_an_unreachable_scheduler_fails_in_seconds_with_one_line():
    tick = time.perf_counter()
    with pytest.raises(SceneError, match=r"^--scheduler: no Dask scheduler answers at tcp://127.0.0.1:1 within 3 s"):
        run_sweep(grid_spec(), scheduler="tcp://127.0.0.1:1")
    assert time.perf_counter() - tick < 15.0
