"""The generated docs: docs/benchmarks.md and the README's headline agree with reports/, and say so."""
import json
import shutil
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.report.docs import HEADLINE_BEGIN, HEADLINE_END
from pipeline.scene import SceneError
from pipeline.stages import run_docs

REPO = Path(__file__).resolve().parents[1]
RESULTS = ("reports/bench/work_precision.json", "reports/stress/summary.json")


def test_the_committed_docs_are_what_the_committed_results_say():
    assert run_docs(REPO, check=True) == [], "run 'euler-disk docs' after 'euler-disk bench' or 'stress'"


@pytest.fixture
def project(tmp_path):
    for name in RESULTS:
        (tmp_path / name).parent.mkdir(parents=True)
        shutil.copy(REPO / name, tmp_path / name)
    (tmp_path / "README.md").write_text(f"# title\n\n{HEADLINE_BEGIN}\nold\n{HEADLINE_END}\n\nrest\n")
    return tmp_path


def test_docs_follow_the_results_and_check_says_when_they_do_not(project, monkeypatch):
    assert run_docs(project) == [Path("docs/benchmarks.md"), Path("README.md")]
    readme = (project / "README.md").read_text()
    assert readme.startswith("# title\n\n") and readme.endswith("\n\nrest\n") and "old" not in readme
    assert run_docs(project, check=True) == []
    bench = json.loads((project / RESULTS[0]).read_text())
    quoted = f"{bench['scenes']['pseudosteady']['speedup_vs_scipy']['1e-6']:.1f}x vs"
    assert quoted in readme and quoted in (project / "docs/benchmarks.md").read_text()
    bench["scenes"]["pseudosteady"]["speedup_vs_scipy"]["1e-6"] = 1.25
    (project / RESULTS[0]).write_text(json.dumps(bench))
    before = (project / "README.md").read_text()
    monkeypatch.chdir(project)
    assert main(["docs", "--check"]) == 1
    assert (project / "README.md").read_text() == before  # --check writes nothing
    assert main(["docs"]) == 0 and "1.2x vs" in (project / "README.md").read_text()


def test_missing_results_or_markers_name_the_fix(project):
    (project / "README.md").write_text("# no markers\n")
    with pytest.raises(SceneError, match="headline"):
        run_docs(project)
    (project / RESULTS[1]).unlink()
    with pytest.raises(SceneError, match="euler-disk stress"):
        run_docs(project)
    assert not (project / "docs").exists()
