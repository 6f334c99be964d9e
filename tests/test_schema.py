"""The one schema (pipeline.schema): its conventions, seen through every model that uses it."""
import dataclasses

import pytest

from pipeline import scene as scene_module
from pipeline.audio.settings import Audio, audio_settings
from pipeline.scene import PAPER_SCENE, Disk, SceneError, load_scene, paper_scene, scene_from_dict
from pipeline.schema.paths import get_path, set_path, split_path
from pipeline.studies.sweep import plan_sweep

from conftest import with_changes

SCENE_YAML = """\
disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
dissipation: {d: [30, 3, 0], beta: 100}
initial: {kind: pseudosteady, theta_deg: 20, P: [1, 1]}
t_end: 16
"""


def _base():
    return paper_scene()


def test_duplicate_keys_are_refused_in_scene_and_sweep_files(tmp_path):
    scene = tmp_path / "dup.yaml"
    scene.write_text(SCENE_YAML.replace("rho: 7860", "rho: 7860, rho: 8000"))
    with pytest.raises(SceneError, match=r"dup\.yaml:1: malformed YAML .*found duplicate key 'rho'"):
        load_scene(scene)
    spec = tmp_path / "spec.yaml"
    spec.write_text("base: pseudosteady\ngrid: {t_end: [1]}\ngrid: {t_end: [2]}\n")
    with pytest.raises(SceneError, match=r"spec\.yaml:3: .*duplicate key 'grid'"):
        plan_sweep(spec)


def test_yaml_1_1_numbers_written_as_strings(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(SCENE_YAML + "solver: {rtol: 1e-9, max_steps: 2e7, fs: 4.41e4}\naudio: {sample_rate: 4.8e4}\n")
    scene = load_scene(f)
    assert scene.disk.E == 193e9 and isinstance(scene.disk.E, float)
    assert scene.solver.rtol == 1e-9 and scene.solver.fs == 44100.0
    assert scene.solver.max_steps == 20_000_000 and isinstance(scene.solver.max_steps, int)
    assert scene.audio == {"sample_rate": "4.8e4"}              # free-form: kept as written ...
    assert audio_settings(scene.audio).sample_rate == 48000     # ... and read by the render settings
    with pytest.raises(SceneError, match=r"^disk\.E: expected a number in SI units, got '193 GPa'; give"):
        scene_from_dict(with_changes(_base(), {"disk.E": "193 GPa"}), name="x")


def test_null_means_absent_so_the_default_applies():
    scene = scene_from_dict(with_changes(_base(), {"g": None, "friction.width": None, "mu": None,
                                                   "solver": {"rtol": None, "fs": None}}), name="x")
    assert scene.g == 9.81 and scene.friction.width == 1e-7 and scene.solver.rtol == 1e-10
    assert scene.mu == (0.2, 0.3, 0.5)
    assert scene_from_dict(with_changes(_base(), {"friction": None}), name="x").friction == scene.friction
    assert audio_settings({"speed": None, "modes": None}) == Audio()
    with pytest.raises(SceneError, match=r"^disk\.E: missing; give Young's modulus"):
        scene_from_dict(with_changes(_base(), {"disk.E": None}), name="x")   # no default: null is missing


@pytest.mark.parametrize("build, expected", [
    (lambda: scene_from_dict(with_changes(_base(), {"dissipation.bta": 1}), name="x"),
     "dissipation.bta: unknown key; did you mean 'beta'?"),
    (lambda: scene_from_dict(with_changes(_base(), {"friction.sign": "Exact"}), name="x"),
     "friction.sign: unknown value 'Exact'; did you mean 'exact'?"),
    (lambda: audio_settings({"sample_rat": 48000}), "audio.sample_rat: unknown key; did you mean 'sample_rate'?"),
    (lambda: plan_sweep({"base": _base(), "gird": {"t_end": [1]}}), "gird: unknown key; did you mean 'grid'?"),
    (lambda: plan_sweep({"base": _base(), "grid": {"disk.rh": [1]}}),
     "grid.disk.rh[0]: disk.rh: unknown key; did you mean 'rho'?"),
])
def test_a_misspelt_key_gets_a_did_you_mean(build, expected):
    with pytest.raises(SceneError) as info:
        build()
    assert str(info.value).startswith(expected) and "\n" not in str(info.value)


def test_an_unknown_key_is_reported_before_the_missing_key_it_stands_for():
    data = with_changes(_base(), {"disk.Rr": 0.5})
    del data["disk"]["R"]
    with pytest.raises(SceneError, match=r"^disk\.Rr: unknown key; did you mean 'R'\?"):
        scene_from_dict(data, name="x")


def test_list_elements_are_dotted_with_their_position():
    with pytest.raises(SceneError, match=r"^dissipation\.d\[1\]: must be >= 0, got -2\.0; give three"):
        scene_from_dict(with_changes(_base(), {"dissipation.d": [1, "-2", 0]}), name="x")


@pytest.mark.parametrize("build, expected", [
    (lambda: scene_from_dict(with_changes(_base(), {"initial.b": -0.1}), name="x"),
     "initial.b: must be > -R cos(theta)/6 = -0.0783"),
    (lambda: plan_sweep({"base": _base(), "grid": {"t_end": [1]}, "random": {"n": 1, "ranges": {"g": [9, 10]}}}),
     "grid: give exactly one of grid and random"),
    (lambda: plan_sweep({"base": _base(), "grid": {"t_end": [1]}, "outputs": ["t_stop"], "plot": "natural_hz"}),
     "plot: 'natural_hz' is not one of the outputs; choose one of t_stop"),
])
def test_cross_field_checks_name_the_field_they_blame(build, expected):
    with pytest.raises(SceneError) as info:
        build()
    assert str(info.value).startswith(expected)


def test_models_are_frozen_and_replace_revalidates():
    scene = scene_from_dict(_base(), name="x")
    for obj, name in [(scene, "t_end"), (scene.disk, "E"), (scene.initial, "theta_deg"), (Audio(), "speed")]:
        with pytest.raises(AttributeError):
            setattr(obj, name, 1.0)
    soft = dataclasses.replace(scene, disk=dataclasses.replace(scene.disk, E="96.5e9"))
    assert soft.disk.E == 96.5e9 and scene.disk.E == 193e9
    with pytest.raises(ValueError):
        dataclasses.replace(scene, t_end=-1.0)
    assert Disk(E=1e9, rho=1, nu=0.3, R=1, c=0.1) == Disk(E=1.0e9, rho=1.0, nu=0.3, R=1.0, c=0.1)


def test_a_start_reads_the_fields_of_other_kinds_as_none():
    state = scene_from_dict(with_changes(_base(), {"initial": {
        "kind": "state", "q": [0, 0, 0.5 * 0.3420201433256687, 0, 0.3490658503988659, 0, 0],
        "qdot": [0] * 7}}), name="s").initial
    assert state.theta_deg is None and state.b is None and state.omega is None
    with pytest.raises(AttributeError):
        state.no_such_field


def test_the_paper_scene_is_the_projects_pseudosteady_scene():
    resolved = load_scene("pseudosteady", params=scene_module.PROJECT_PARAMS).to_dict()
    del resolved["name"]
    assert PAPER_SCENE == paper_scene() == resolved
    soft = paper_scene(disk={"E": 96.5e9}, initial={"kind": "axis_spin", "theta_deg": 20, "omega": -1.5})
    assert soft["disk"] == {**PAPER_SCENE["disk"], "E": 96.5e9}
    assert soft["initial"] == {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5}   # replaced whole
    soft["disk"]["E"] = 0
    assert paper_scene()["disk"]["E"] == 193e9                                     # a fresh copy each time


def test_the_paper_scene_without_params_yaml_names_the_file(tmp_path, monkeypatch):
    missing = tmp_path / "params.yaml"
    monkeypatch.setattr(scene_module, "PROJECT_PARAMS", missing)
    scene_module._project_scene.cache_clear()
    try:
        with pytest.raises(SceneError, match=rf"^{missing}: params file not found .*scenes\.pseudosteady"):
            paper_scene()
    finally:
        scene_module._project_scene.cache_clear()


def test_one_dotted_path_setter_for_set_and_sweeps():
    assert split_path("dissipation.d[0]") == [("dissipation", "dissipation"), ("d", "dissipation.d"),
                                              (0, "dissipation.d[0]")]
    assert [p for p, _ in split_path("dissipation.d.0")] == ["dissipation", "d", 0]
    data = {"dissipation": {"d": [30, 3, 0]}}
    set_path(data, "dissipation.d[1]", 5, schema=scene_module.Scene)
    set_path(data, "solver.rtol", 1e-9, schema=scene_module.Scene)         # a section is created
    set_path(data, "audio.a.b", [1], schema=scene_module.Scene)            # anything inside free-form data
    assert data == {"dissipation": {"d": [30, 5, 0]}, "solver": {"rtol": 1e-9}, "audio": {"a": {"b": [1]}}}
    assert get_path(data, "dissipation.d.1") == 5 and get_path(data, "disk.E") is None
    with pytest.raises(SceneError, match=r"^initial\.theta: unknown key; did you mean 'theta_deg'\?"):
        set_path(data, "initial.theta", 20, schema=scene_module.Scene)
