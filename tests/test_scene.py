"""Scene loading and validation: every bad input is one SceneError of one line naming the field."""
import json
import math
import warnings

import pytest
import yaml

from pipeline.physics.initial import rolling_velocity

from conftest import DELETE, with_changes

from pipeline.physics.friction import SIGN_LAWS
from pipeline.scene import (
    DEFAULT_SIGN_WIDTH,
    MODELS,
    SCENE_MODELS,
    Disk,
    Dissipation,
    Friction,
    Initial,
    Scene,
    SceneError,
    Solver,
    load_scene,
    scene_from_dict,
    scene_names,
)

# The paper's pseudosteady scene, written the way people write it (193e9 is a string
# to YAML 1.1).
PSEUDOSTEADY_YAML = """\
disk: {E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}
dissipation: {d: [30, 3, 0], beta: 100}
initial: {kind: pseudosteady, theta_deg: 20, P: [1, 1]}
t_end: 16
"""

PARAMS_YAML = f"""\
other_stage_setting: 3
scenes:
  pseudosteady:
{''.join('    ' + line + chr(10) for line in PSEUDOSTEADY_YAML.splitlines())}
  soft:
    disk: {{E: 96.5e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}}
    dissipation: {{d: [30, 3, 0], beta: 100}}
    initial: {{kind: pseudosteady, theta_deg: 20, P: [1, 1]}}
    t_end: 8
  nonsteady:
    disk: {{E: 193e9, rho: 7860, nu: 0.30, R: 0.5, c: 0.01}}
    dissipation: {{d: [15, 1.5, 0], beta: 100}}
    initial: {{kind: axis_spin, theta_deg: 20, omega: -1.5, P: [1, 1]}}
    t_end: 16
    solver: {{rtol: 1e-9, fs: 44100}}
    analysis: {{tracks: [theta, w1]}}
"""

BASE = yaml.safe_load(PSEUDOSTEADY_YAML)
R, THETA = 0.5, math.radians(20.0)
STATE = {
    "kind": "state",
    "q": [0.0, 0.0, R * math.sin(THETA), 0.0, THETA, 0.0, 0.0],
    "qdot": [*rolling_velocity(0.0, THETA, (1.0, 0.0, -2.0), R).tolist(), 1.0, 0.0, -2.0, 0.0],
}
AXIS = {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5}
def mutate(changes):
    """BASE with {dotted.path: value} applied (DELETE removes the key)."""
    return with_changes(BASE, changes)


@pytest.fixture
def params(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text(PARAMS_YAML)
    return p


# (id, changes to BASE, text the message must contain)
BAD = [
    ("unknown-disk-key", {"disk.Rr": 0.4}, "disk.Rr: unknown key; did you mean 'R'?"),
    ("unknown-top-key", {"t_ned": 3}, "t_ned: unknown key; did you mean 't_end'?"),
    ("unknown-solver-key", {"solver.RTOL": 1e-9}, "solver.RTOL: unknown key; did you mean 'rtol'?"),
    ("missing-E", {"disk.E": DELETE}, "disk.E: missing; give Young's modulus in Pa, e.g. 193e9"),
    ("null-E", {"disk.E": None}, "disk.E: missing"),
    ("missing-disk", {"disk": DELETE}, "disk: missing"),
    ("disk-not-mapping", {"disk": [1, 2]}, "disk: expected a mapping"),
    ("missing-dissipation", {"dissipation": DELETE}, "dissipation: missing"),
    ("missing-beta", {"dissipation.beta": DELETE}, "dissipation.beta: missing"),
    ("missing-t_end", {"t_end": DELETE}, "t_end: missing"),
    ("missing-initial", {"initial": DELETE}, "initial: missing"),
    ("missing-kind", {"initial.kind": DELETE}, "initial.kind: missing"),
    ("E-negative", {"disk.E": -1.0}, "disk.E: must be in [1000, 1e+16], got -1.0"),
    ("E-word", {"disk.E": "193 GPa"}, "disk.E: expected a number"),
    ("E-list", {"disk.E": [193e9]}, "disk.E: expected a number, got a list"),
    ("E-bool", {"disk.E": True}, "disk.E: expected a number, got a boolean"),
    ("E-nan-string", {"disk.E": "nan"}, "disk.E: must be a finite number"),
    ("E-nan", {"disk.E": float("nan")}, "disk.E: must be a finite number"),
    ("rho-inf", {"disk.rho": float("inf")}, "disk.rho: must be a finite number"),
    ("rho-minus-inf-string", {"disk.rho": "-inf"}, "disk.rho: must be a finite number"),
    ("nu-half", {"disk.nu": 0.5}, "disk.nu: must be in (-1, 0.5)"),
    ("nu-minus-one", {"disk.nu": -1}, "disk.nu: must be in (-1, 0.5)"),
    ("R-zero", {"disk.R": 0}, "disk.R: must be in [0.0001, 100], got 0"),
    ("c-negative", {"disk.c": -0.01}, "disk.c: must be > 0"),
    ("g-zero", {"g": 0}, "g: must be in (0, 1e3], got 0"),
    ("g-string", {"g": "earth"}, "g: expected a number"),
    ("beta-negative", {"dissipation.beta": -1}, "dissipation.beta: must be >= 0"),
    ("d-two-values", {"dissipation.d": [1, 2]}, "dissipation.d: expected 3 values, got 2"),
    ("d-negative", {"dissipation.d": [1, -2, 3]}, "dissipation.d[1]: must be >= 0"),
    ("d-scalar", {"dissipation.d": 30}, "dissipation.d: expected a list"),
    ("d-string-element", {"dissipation.d": [30, "x", 0]}, "dissipation.d[1]: expected a number"),
    ("theta-zero", {"initial.theta_deg": 0}, "initial.theta_deg: must be in [0.001, 90), got 0"),
    ("theta-ninety", {"initial.theta_deg": 90}, "initial.theta_deg: must be in [0.001, 90), got 90"),
    ("theta-missing", {"initial.theta_deg": DELETE}, "initial.theta_deg: missing"),
    ("kind-typo", {"initial.kind": "pseudo"}, "did you mean 'pseudosteady'?"),
    ("kind-not-string", {"initial.kind": 3}, "initial.kind: expected a string"),
    ("b-below-bound", {"initial.b": -0.1}, "initial.b: must be > -R cos(theta)/6 = -0.0783"),
    ("omega-in-pseudosteady", {"initial.omega": 1.0}, "initial.omega: not used by kind 'pseudosteady'"),
    ("q-in-pseudosteady", {"initial.q": [0] * 7}, "initial.q: not used by kind 'pseudosteady'"),
    ("initial-typo", {"initial.theta": 20}, "initial.theta: unknown key; did you mean 'theta_deg'?"),
    ("P-three-values", {"initial.P": [1, 1, 0]}, "initial.P: expected 2 values, got 3"),
    ("P-string", {"initial.P": "1, 1"}, "initial.P: expected a list"),
    ("phi-inf", {"initial.phi_deg": ".inf"}, "initial.phi_deg: expected a number"),
    ("axis-no-omega", {"initial": {"kind": "axis_spin", "theta_deg": 20}}, "initial.omega: missing"),
    ("axis-omega-zero", {"initial": {**AXIS, "omega": 0}}, "initial.omega: must be non-zero"),
    ("axis-with-b", {"initial": {**AXIS, "b": 0}}, "initial.b: not used by kind 'axis_spin'"),
    ("state-q-six", {"initial": {**STATE, "q": STATE["q"][:6]}}, "initial.q: expected 7 values, got 6"),
    ("state-not-rolling", {"initial": {**STATE, "qdot": [0.0, 0.0, 0.0, 1.0, 0.0, -2.0, 0.0]}},
     "initial.qdot[0:3]: x1', y1', z1'"),
    ("state-no-qdot", {"initial": {k: v for k, v in STATE.items() if k != "qdot"}},
     "initial.qdot: missing"),
    ("state-qdot-word", {"initial": {**STATE, "qdot": [0, 0, 0, "fast", 0, 0, 0]}},
     "initial.qdot[3]: expected a number"),
    ("state-z1-off", {"initial": {**STATE, "q": [0, 0, 0.2, 0, THETA, 0, 0]}},
     f"initial.q[2]: z1 = 0.2 m breaks the contact constraint z1 = R sin(theta); "
     f"set q[2] to {R * math.sin(THETA)!r}"),
    ("state-theta-large", {"initial": {**STATE, "q": [0, 0, R * math.sin(2.0), 0, 2.0, 0, 0]}},
     "initial.q[4]: theta must be in (0, pi/2)"),
    ("state-with-theta_deg", {"initial": {**STATE, "theta_deg": 20}},
     "initial.theta_deg: not used by kind 'state'"),
    ("t_end-zero", {"t_end": 0}, "t_end: must be > 0"),
    ("t_end-list", {"t_end": [16]}, "t_end: expected a number"),
    ("rtol-large", {"solver.rtol": 0.1}, "solver.rtol: must be in [1e-14, 1e-2], got 0.1"),
    ("rtol-zero", {"solver.rtol": 0}, "solver.rtol: must be in [1e-14, 1e-2], got 0"),
    ("fs-negative", {"solver.fs": -44100}, "solver.fs: must be > 0"),
    ("theta_min-ninety", {"solver.theta_min_deg": 90}, "solver.theta_min_deg: must be in [0, 90)"),
    ("max_steps-zero", {"solver.max_steps": 0}, "solver.max_steps: must be positive"),
    ("max_steps-fraction", {"solver.max_steps": 1.5}, "solver.max_steps: must be a whole number"),
    ("max_steps-bool", {"solver.max_steps": True}, "solver.max_steps: expected a number"),
    ("solver-not-mapping", {"solver": "rk45"}, "solver: expected a mapping"),
    ("sign-unknown", {"friction.sign": "smoth"}, "friction.sign: unknown value 'smoth'; did you mean 'smooth'?"),
    ("width-zero", {"friction.width": 0}, "friction.width: must be in [1e-12, 1e3], got 0"),
    ("mu-negative", {"mu": [0.2, -0.1]}, "mu[1]: must be > 0"),
    ("mu-scalar", {"mu": 0.3}, "mu: expected a list"),
    ("mu-empty", {"mu": []}, "mu: expected at least one value"),
    ("model-unknown", {"model": "elastic"}, "model: unknown value 'elastic'"),
    ("analysis-scalar", {"analysis": 3}, "analysis: expected a mapping or a list"),
    ("analysis-nan", {"analysis": {"gain": float("nan")}}, "analysis.gain: must be a finite number"),
    ("audio-int-key", {"audio": {1: "x"}}, "audio.1: key 1 is not a string"),
    ("name-mismatch", {"name": "other"}, "name: 'other' does not match the scene's name 'test'"),
]


@pytest.mark.parametrize("changes, expected", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_scene_is_one_line_naming_the_field(changes, expected):
    with pytest.raises(SceneError) as info:
        scene_from_dict(mutate(changes), name="test")
    message = str(info.value)
    assert "\n" not in message
    assert expected in message
    assert message.startswith(expected.split(":")[0] + ":") or expected.startswith("did you")
    assert isinstance(info.value, ValueError)


def test_bad_input_count():
    assert len(BAD) >= 30
    assert len({b[0] for b in BAD}) == len(BAD)


def test_top_level_must_be_a_mapping():
    with pytest.raises(SceneError, match="must be a mapping"):
        scene_from_dict([1, 2], name="x")


def test_good_scene_defaults():
    scene = scene_from_dict(BASE, name="pseudosteady")
    assert scene.name == "pseudosteady"
    assert scene.disk == Disk(E=193e9, rho=7860.0, nu=0.3, R=0.5, c=0.01)
    assert isinstance(scene.disk.E, float)
    assert scene.g == 9.81
    assert scene.dissipation == Dissipation(d=(30.0, 3.0, 0.0), beta=100.0)
    assert scene.initial == Initial(kind="pseudosteady", theta_deg=20.0, b=0.0, P=(1.0, 1.0),
                                    phi_deg=0.0, psi_deg=0.0)
    assert scene.initial.omega is None and scene.initial.q is None and scene.initial.qdot is None
    assert scene.t_end == 16.0
    assert scene.friction == Friction() == Friction(sign="smooth", width=DEFAULT_SIGN_WIDTH)
    assert scene.friction.sign in SIGN_LAWS
    assert scene.solver == Solver(rtol=1e-10, fs=None, theta_min_deg=1.0, max_steps=20_000_000)
    assert scene.model == "auto" and scene.model in SCENE_MODELS and "auto" not in MODELS
    assert scene.mu == (0.2, 0.3, 0.5)
    assert scene.analysis is None and scene.audio is None
    with pytest.raises(AttributeError):
        scene.t_end = 1.0  # frozen


def test_disk_derived_quantities():
    disk = scene_from_dict(BASE, name="p").disk
    assert disk.mass == pytest.approx(7860 * 0.01 * math.pi * 0.25)
    assert disk.stiffness == pytest.approx(2 * math.pi * 193e9 * 1e-6 / (3 * 0.7 * 0.25))
    assert disk.k == pytest.approx(38383, abs=1)
    soft = Disk(E=96.5e9, rho=7860, nu=0.3, R=0.5, c=0.01)
    assert soft.k == pytest.approx(27141, abs=1)


def test_other_kinds_load():
    axis = scene_from_dict(mutate({"initial": AXIS}), name="a").initial
    assert axis == Initial(kind="axis_spin", theta_deg=20.0, omega=-1.5, P=(0.0, 0.0),
                           phi_deg=0.0, psi_deg=0.0)
    state = scene_from_dict(mutate({"initial": STATE}), name="s").initial
    assert state.kind == "state" and len(state.q) == 7 and state.qdot[5] == -2.0
    assert state.theta_deg is None and state.P is None


def test_numbers_as_strings(tmp_path):
    raw = yaml.safe_load(PSEUDOSTEADY_YAML)
    assert raw["disk"]["E"] == "193e9"            # what YAML 1.1 does
    f = tmp_path / "steel.yaml"
    f.write_text(PSEUDOSTEADY_YAML + "solver: {rtol: 1e-9, max_steps: 2e7}\nfriction: {width: 1.5e-3}\n")
    scene = load_scene(f)
    assert scene.name == "steel"
    assert scene.disk.E == 193e9
    assert scene.solver.rtol == 1e-9
    assert scene.solver.max_steps == 20_000_000 and isinstance(scene.solver.max_steps, int)
    assert scene.friction.width == 1.5e-3


def test_null_means_absent():
    scene = scene_from_dict(mutate({"g": None, "solver": None, "initial.b": None,
                                    "initial.omega": None}), name="p")
    assert scene.g == 9.81 and scene.solver == Solver() and scene.initial.b == 0.0


def test_load_by_name_and_scene_names(params):
    assert scene_names(params) == ["pseudosteady", "soft", "nonsteady"]
    soft = load_scene("soft", params=params)
    assert soft.name == "soft" and soft.disk.E == 96.5e9 and soft.t_end == 8.0
    non = load_scene("nonsteady", params=params)
    assert non.initial.kind == "axis_spin" and non.solver.fs == 44100.0
    assert non.analysis == {"tracks": ["theta", "w1"]}


def test_overrides(params):
    scene = load_scene("pseudosteady", params=params,
                       overrides=["disk.E=96.5e9", "solver.rtol=1e-8", "dissipation.d.0=15",
                                  "initial.P=[2, 3]", "audio.transpose=48"])
    assert scene.disk.E == 96.5e9
    assert scene.solver.rtol == 1e-8          # section absent from the file: created
    assert scene.dissipation.d == (15.0, 3.0, 0.0)
    assert scene.initial.P == (2.0, 3.0)
    assert scene.audio == {"transpose": 48}
    # switching kind: drop the other kind's keys with null
    spin = load_scene("pseudosteady", params=params,
                      overrides=["initial.kind=axis_spin", "initial.omega=-1.5", "initial.b=null"])
    assert spin.initial.kind == "axis_spin" and spin.initial.omega == -1.5
    # the file is not modified by overrides
    assert load_scene("pseudosteady", params=params).disk.E == 193e9


@pytest.mark.parametrize("override, expected", [
    ("disk.Rr=0.4", "disk.Rr: unknown key in --set disk.Rr; did you mean 'R'?"),
    ("dsk.E=1", "dsk: unknown key in --set dsk.E; did you mean 'disk'?"),
    ("disk.E", "expected key.path=value"),
    ("disk.E.x=1", "disk.E.x: 'disk.E' has no sub-keys"),
    ("t_end.x=1", "t_end.x: 't_end' is a value, not a section"),
    ("dissipation.d.5=1", "dissipation.d.5: index 5 out of range"),
    ("disk.E=[1, 2", "--set disk.E:1: malformed YAML"),
])
def test_bad_override(params, override, expected):
    with pytest.raises(SceneError) as info:
        load_scene("pseudosteady", params=params, overrides=[override])
    assert "\n" not in str(info.value)
    assert expected in str(info.value)


def test_bad_override_value_is_blamed_on_the_override(params):
    with pytest.raises(SceneError) as info:
        load_scene("pseudosteady", params=params, overrides=["disk.E=-5"])
    assert str(info.value).startswith("disk.E: must be in [1000, 1e+16], got -5.0 (from --set disk.E=-5)")


def test_error_in_params_names_file_and_scene(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text(PARAMS_YAML.replace("t_end: 8", "t_end: -8"))
    with pytest.raises(SceneError) as info:
        load_scene("soft", params=p)
    assert str(info.value) == f"{p}: scenes.soft.t_end: must be > 0, got -8.0; " \
                              "give the simulated time in s, > 0, e.g. 16"


def test_round_trip(params):
    for name in scene_names(params):
        scene = load_scene(name, params=params)
        data = scene.to_dict()
        assert json.loads(json.dumps(data, allow_nan=False)) == data   # plain JSON
        assert isinstance(data["dissipation"]["d"], list)
        assert scene_from_dict(data, name=scene.name) == scene
    state = scene_from_dict(mutate({"initial": STATE, "mu": [0.4], "analysis": [1, {"a": None}]}),
                            name="s")
    assert scene_from_dict(json.loads(json.dumps(state.to_dict())), name="s") == state


def test_round_trip_through_a_file(tmp_path, params):
    scene = load_scene("nonsteady", params=params)
    f = tmp_path / "resolved.yaml"
    f.write_text(yaml.safe_dump(scene.to_dict()))
    assert load_scene(f) == scene          # the name comes from the file's name: key


def test_thick_disk_warns():
    with pytest.warns(UserWarning, match=r"disk\.c: c/R = 0\.2 > 0\.1"):
        scene = scene_from_dict(mutate({"disk.c": 0.1}), name="thick")
    assert scene.disk.c == 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene_from_dict(BASE, name="thin")


def test_malformed_yaml_names_file_and_line(tmp_path):
    f = tmp_path / "broken.yaml"
    f.write_text("disk:\n  E: 1\n  rho: [1, 2\nt_end: 3\n")
    with pytest.raises(SceneError) as info:
        load_scene(f)
    message = str(info.value)
    assert "\n" not in message and f"{f}:" in message and "malformed YAML at line" in message


def test_duplicate_key_is_an_error(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text(PSEUDOSTEADY_YAML + "t_end: 8\n")
    with pytest.raises(SceneError, match=r"dup\.yaml:5: .*duplicate key 't_end'"):
        load_scene(f)


@pytest.mark.parametrize("text, expected", [
    ("[1, 2]\n", "top level must be a mapping, got a list"),
    ("", "top level must be a mapping, got an empty file"),
])
def test_scene_file_top_level(tmp_path, text, expected):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(SceneError, match=expected):
        load_scene(f)


def test_params_file_passed_as_scene_file(params):
    with pytest.raises(SceneError, match="scenes: unknown key .*params file"):
        load_scene(params)


def test_unknown_scene_name(params):
    with pytest.raises(SceneError) as info:
        load_scene("sofft", params=params)
    message = str(info.value)
    assert "\n" not in message
    assert "did you mean 'soft'?" in message
    assert "available scenes: pseudosteady, soft, nonsteady" in message


def test_missing_files(tmp_path):
    (tmp_path / "here.yaml").write_text("a: 1\n")
    with pytest.raises(SceneError, match=r"params file not found.*here\.yaml"):
        load_scene("soft", params=tmp_path / "nope.yaml")
    with pytest.raises(SceneError, match=r"scene file not found.*here\.yaml"):
        load_scene(tmp_path / "missing.yaml")
    with pytest.raises(SceneError, match="params file not found"):
        scene_names(tmp_path / "nope.yaml")


def test_params_without_scenes(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("x: 1\n")
    with pytest.raises(SceneError, match=r"scenes: missing"):
        scene_names(p)


def test_scene_is_a_dataclass_you_can_build():
    scene = Scene(name="x", disk=Disk(E=1e9, rho=1000, nu=0.3, R=0.1, c=0.001),
                  dissipation=Dissipation(d=(0, 0, 0), beta=0),
                  initial=Initial(kind="pseudosteady", theta_deg=10, b=0, P=(0, 0),
                                  phi_deg=0, psi_deg=0),
                  t_end=1.0)
    assert scene.g == 9.81 and scene.solver.max_steps == 20_000_000
    assert scene_from_dict(scene.to_dict(), name="x") == scene


def test_project_params_load():
    """Every scene in the project's own params.yaml validates (skipped if there is none)."""
    from pathlib import Path

    project = Path(__file__).resolve().parent.parent / "params.yaml"
    if not project.is_file():
        pytest.skip("no params.yaml in the project yet")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in scene_names(project):
            scene = load_scene(name, params=project)
            assert scene_from_dict(scene.to_dict(), name=name) == scene
