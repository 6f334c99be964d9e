"""An edit of a module makes stale exactly the stages whose modules reach it (in a copy of the package)."""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
STAGES = ("simulate", "analyze", "render", "report", "index")

# The code digest of every stage and the input digest of those euler-disk run skips when up to date.
SCRIPT = """\
import json
from pipeline.stages.common import code_digest, stage_digest
print(json.dumps({"code": {s: code_digest(s) for s in %r},
                  "input": {s: stage_digest({}, s) for s in ("simulate", "analyze", "render")}}))
""" % (STAGES,)


@pytest.fixture
def package(tmp_path):
    shutil.copytree(REPO / "pipeline", tmp_path / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "pipeline"


def _digests(package):
    env = {**os.environ, "PYTHONPATH": str(package.parent)}
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env,
                          cwd=package.parent, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _stale_after(package, module):
    before = _digests(package)
    with open(package / module, "a") as f:
        f.write("# edited\n")
    after = _digests(package)
    assert [s for s in after["input"] if after["input"][s] != before["input"][s]] == \
        [s for s in after["input"] if after["code"][s] != before["code"][s]]  # the input digest reads the code's
    return [s for s in STAGES if after["code"][s] != before["code"][s]]


@pytest.mark.parametrize("module, stale", [
    ("report/html.py", ["index"]),  # euler-disk run reruns report and index anyway; simulate etc. stay
    ("report/figures.py", ["report", "index"]),
    ("audio/synthesis.py", ["render"]),
    ("analysis/natural.py", ["analyze", "render", "report", "index"]),
    ("physics/switching.py", ["simulate"]),  # only the simulation imports it
    ("physics/friction.py", list(STAGES)),
])
def test_an_edit_makes_stale_the_stages_that_import_it(package, module, stale):
    assert _stale_after(package, module) == stale
