"""The report: figures per scene, and index.html opened in a real headless Chromium."""
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from pipeline.report import figures
from pipeline.stages import run_analyze, run_index, run_report, run_simulate
from pipeline.stages.report import FIGURES, TRAJECTORY_FIGURES, planned_figures

from conftest import make_scene

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--allow-file-access-from-files", "--virtual-time-budget=15000"]


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    data, reports = root / "data", root / "reports"
    for name, E in (("steel", 193e9), ("soft", 96.5e9)):
        run_simulate(make_scene(name=name, disk={"E": E}, t_end=8.0), data / name, fs=1000.0)
        run_analyze(data / name)
        run_report(data / name, reports / name)
    page, comparisons = run_index(["steel", "soft"], data_dir=data, reports_dir=reports)
    assert [(c["a"], c["b"]) for c in comparisons] == [("steel", "soft")]
    assert (reports / "compare" / "soft_vs_steel.json").exists()
    return root, page


def test_every_planned_figure_is_drawn(project):
    root, _ = project
    for name in ("steel", "soft"):
        planned = [file for file, _ in planned_figures(root / "data" / name)]
        assert len(planned) >= 10 and {"rise.png", "exponents.png"} <= set(planned)
        for file in planned:
            png = root / "reports" / name / file
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


def test_index_has_a_section_per_scene_and_the_material_table(project):
    _, page = project
    text = page.read_text()
    assert text.count("<section id=") == 2 and "Material pairs" in text
    assert "forced / (|psi&#x27;|/2pi), median" in text


def test_index_starts_with_the_verdicts_on_the_papers_claims(project):
    root, page = project
    claims = json.loads((root / "reports" / "claims.json").read_text())
    assert claims["scenes"]["reference"] == "steel" and claims["scenes"]["softer"] == "soft"
    assert claims["verdicts"]["9"] == "holds"  # the softer disk: louder, at the same forced pitch
    assert claims["verdicts"]["4"] == "holds in shape, not in value"  # forced / psi' ~ 0.8, not 1
    text = page.read_text()
    assert text.index('id="claims"') < text.index("<section id=")


def chromium(*args, user_data_dir):
    assert CHROMIUM, "the report test needs Chromium: apt-get install chromium (.ci/run installs it)"
    return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={user_data_dir}", *args],
                          capture_output=True, text=True, timeout=120)


def test_page_loads_in_chromium_with_no_broken_link(project, tmp_path):
    root, page = project
    dom = chromium("--dump-dom", page.as_uri(), user_data_dir=tmp_path / "profile-dom").stdout
    status = re.search(r'id="load-status"[^>]*data-broken="(\d+)"[^>]*>([^<]*)<', dom)
    assert status, "the page's load check did not run"
    assert status.group(1) == "0", status.group(2)
    assert int(re.search(r"images=(\d+)", status.group(2)).group(1)) >= 20
    shot = root / "reports" / "screenshot.png"
    chromium(f"--screenshot={shot}", "--window-size=1100,3000", page.as_uri(), user_data_dir=tmp_path / "profile-shot")
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20000


def test_a_missing_image_is_reported_broken(project, tmp_path):
    root, page = project
    broken = root / "reports" / "broken.html"
    broken.write_text(page.read_text().replace("steel/w1.png", "steel/missing.png"))
    dom = chromium("--dump-dom", broken.as_uri(), user_data_dir=tmp_path / "profile").stdout
    assert 'data-broken="1"' in dom and "steel/missing.png" in dom


@pytest.fixture
def copied(project, tmp_path):
    """``(data, reports)``: a copy of the project's folders that a test may change."""
    root, _ = project
    data, reports = tmp_path / "data", tmp_path / "reports"
    shutil.copytree(root / "data", data)
    shutil.copytree(root / "reports", reports)
    return data, reports


def test_a_rerun_draws_only_the_figures_whose_inputs_changed(copied, tmp_path):
    data, reports = copied
    steel = reports / "steel"
    planned = [file for file, _ in planned_figures(data / "steel")]
    assert run_report(data / "steel", steel) == {"drawn": [], "kept": planned}
    (steel / "w1.png").write_bytes(b"edited")
    assert run_report(data / "steel", steel)["drawn"] == ["w1.png"]
    # Other analysis settings: the figures of the trajectory alone stay, those of the analysis are redrawn.
    run_analyze(data / "steel", scene=make_scene(name="steel", t_end=8.0, mu=[0.25]))
    again = run_report(data / "steel", steel)
    assert again["kept"] == [name for name in planned if name in TRAJECTORY_FIGURES] and len(again["kept"]) == 6
    assert again["drawn"] == [name for name in planned if name not in TRAJECTORY_FIGURES]
    # A figure the stage drew before and no longer plans is removed; a record naming a path is not followed.
    record = json.loads((steel / FIGURES).read_text())
    (steel / "old.png").write_bytes(b"old")
    (tmp_path / "outside.png").write_bytes(b"keep")
    record["files"].update({"old.png": "0" * 64, "../outside.png": "0" * 64})
    (steel / FIGURES).write_text(json.dumps(record))
    assert run_report(data / "steel", steel)["drawn"] == []
    assert not (steel / "old.png").exists() and (tmp_path / "outside.png").read_bytes() == b"keep"


def test_the_index_is_written_only_when_its_inputs_changed(copied):
    data, reports = copied
    page = reports / "index.html"
    stamp = page.stat().st_mtime_ns
    assert run_index(["steel", "soft"], data_dir=data, reports_dir=reports) == (page, None)
    assert page.stat().st_mtime_ns == stamp
    run_analyze(data / "soft", scene=make_scene(name="soft", disk={"E": 96.5e9}, t_end=8.0, mu=[0.25]))
    _, comparisons = run_index(["steel", "soft"], data_dir=data, reports_dir=reports)
    assert [(c["a"], c["b"]) for c in comparisons] == [("steel", "soft")] and page.stat().st_mtime_ns != stamp
    page.write_text("edited")                                            # a page it did not write is replaced
    assert run_index(["steel", "soft"], data_dir=data, reports_dir=reports)[1] is not None
    assert "<section id=" in page.read_text()


def test_a_spectrogram_of_a_fast_signal_is_drawn_from_its_decimated_band():
    """Above fmax nothing is drawn, so the signal is decimated first: a tone just below fmax keeps
    its power (-3 dB for a unit sine) and one far above it does not alias into the picture."""
    fs, fmax = 96_000.0, 2_000.0
    t = np.arange(int(4 * fs)) / fs
    x = np.sin(2 * np.pi * 1_900.0 * t) + np.sin(2 * np.pi * 4_300.0 * t)  # 4.3 kHz would alias to 752 Hz
    image = figures.spectrogram(x, fs, title="tone", fmax=fmax).axes[0].images[0]
    db = image.get_array().max(axis=1)
    f = np.linspace(*image.get_extent()[2:], db.size)
    assert f[np.argmax(db)] == pytest.approx(1_900.0, abs=5.0)
    assert db.max() == pytest.approx(10 * np.log10(0.5), abs=0.5)
    assert db[(f > 700) & (f < 800)].max() < db.max() - 60


def test_a_long_line_is_drawn_through_the_samples_its_pixels_show():
    """pixel_envelope keeps, per bin, the first, last, lowest and highest sample of every signal:
    far fewer samples, each bin's extremes the same, the ends kept, time order kept."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 10.0, 500_001)
    y = np.sin(40.0 * t) + 0.1 * rng.standard_normal(t.size)
    z = np.cumsum(rng.standard_normal(t.size))
    kept_t, kept_y, kept_z = figures.pixel_envelope(t, y, z, columns=1000)
    assert kept_t.size <= 8 * 1000 and kept_t.size < t.size / 50
    assert np.all(np.diff(kept_t) > 0) and kept_t[0] == t[0] and kept_t[-1] == t[-1]
    edges = np.searchsorted(t, kept_t)                           # every kept sample is a sample
    assert np.array_equal(y[edges], kept_y) and np.array_equal(z[edges], kept_z)
    per = -(-t.size // 1000)                                     # samples per bin
    for b in (0, 417, t.size // per):
        inside = (edges >= b * per) & (edges < (b + 1) * per)
        for full, kept in ((y, kept_y), (z, kept_z)):
            assert kept[inside].max() == full[b * per:(b + 1) * per].max()
            assert kept[inside].min() == full[b * per:(b + 1) * per].min()
    short = np.arange(100.0)
    assert figures.pixel_envelope(short, short)[0] is short      # nothing to thin
