"""Importing the package and its stage modules changes nothing: numba, matplotlib, the cache folders."""
import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# Imports every stage module (and the command line) in a fresh process; prints the state of
# numba's and matplotlib's configuration before and after, and the kernels compiled or loaded.
SCRIPT = """\
import importlib, json, sys
import matplotlib, numba
from numba.core.dispatcher import Dispatcher

def state():
    rc = dict(dict.items(matplotlib.rcParams))  # not rcParams["backend"]: reading it picks a backend
    return {"cache_dir": numba.config.CACHE_DIR, "rc": {key: repr(value) for key, value in rc.items()}}

before = state()
import pipeline
for name in ("simulate", "analyze", "render", "report", "index", "compare", "docs"):
    importlib.import_module(f"pipeline.stages.{name}")
import pipeline.cli, pipeline.report.figures
compiled = sorted(f"{module}.{name}" for module in list(sys.modules) if module.startswith("pipeline")
                  for name, value in vars(sys.modules[module]).items()
                  if isinstance(value, Dispatcher) and value.signatures)
print(json.dumps({"before": before, "after": state(), "compiled": compiled,
                  "pyplot": "matplotlib.pyplot" in sys.modules}))
"""


def test_importing_the_package_changes_nothing(tmp_path):
    cache = tmp_path / "cache"
    old = [cache / "euler-disk" / f"numba-0.0-{i:016x}" for i in range(40)]  # more than the CLI keeps
    for path in old:
        path.mkdir(parents=True)
    env = {key: value for key, value in os.environ.items() if key not in ("NUMBA_CACHE_DIR", "MPLBACKEND")}
    env.update(PYTHONPATH=str(REPO), XDG_CACHE_HOME=str(cache))
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, cwd=REPO,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["after"]["cache_dir"] == result["before"]["cache_dir"]
    assert result["after"]["rc"] == result["before"]["rc"]  # the backend included: no matplotlib.use
    assert not result["pyplot"]
    assert result["compiled"] == []
    assert sorted((cache / "euler-disk").rglob("*")) == old  # none created, none pruned (matplotlib's are its own)
