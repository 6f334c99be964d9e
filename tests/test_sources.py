"""The static import graph of the package (pipeline._sources) on a small package and on this one."""
import textwrap

from pipeline import _sources


def _package(root, files):
    for relative, text in files.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root / "pkg"


FILES = {
    "pkg/__init__.py": '"""Nothing imported."""\n',
    "pkg/a.py": "import os\nfrom . import b\nfrom .sub.c import VALUE\n",
    "pkg/b.py": "import numpy as np\n",
    "pkg/sub/__init__.py": "from .d import helper\n",
    "pkg/sub/c.py": """\
        VALUE = 1


        def later():
            from ..e import late  # runs when later() does: it counts
            return late
        """,
    "pkg/sub/d.py": "import pkg.b\n",
    "pkg/e.py": "late = 2\n",
    "pkg/f.py": "from .a import VALUE\n",
    "pkg/alone.py": "import json\n",
}


def test_module_files_name_packages_by_their_init(tmp_path):
    files = _sources.module_files(_package(tmp_path, FILES))
    assert files["pkg"].name == "__init__.py" and files["pkg.sub"] == tmp_path / "pkg/sub/__init__.py"
    assert sorted(files) == ["pkg", "pkg.a", "pkg.alone", "pkg.b", "pkg.e", "pkg.f", "pkg.sub", "pkg.sub.c",
                             "pkg.sub.d"]


def test_direct_imports_resolve_relative_and_absolute_imports_and_add_the_package(tmp_path):
    graph = _sources.import_graph(_package(tmp_path, FILES))
    assert graph["pkg.a"] == {"pkg", "pkg.b", "pkg.sub.c"}  # os is not in the package; pkg.sub comes with pkg.sub.c
    assert graph["pkg.sub.c"] == {"pkg.sub", "pkg.e"}  # from ..e, inside a function
    assert graph["pkg.sub"] == {"pkg", "pkg.sub.d"}  # from .d in a package's __init__: its own module
    assert graph["pkg.sub.d"] == {"pkg.sub", "pkg.b"}
    assert graph["pkg.f"] == {"pkg", "pkg.a"}  # VALUE is an attribute, not a module
    assert graph["pkg"] == set()


def test_the_closure_is_transitive_and_includes_the_packages(tmp_path):
    graph = _sources.import_graph(_package(tmp_path, FILES))
    assert _sources.closure(graph, ["pkg.sub.d"]) == {"pkg", "pkg.sub", "pkg.sub.d", "pkg.b"}
    assert _sources.closure(graph, ["pkg.f"]) == {"pkg", "pkg.f", "pkg.a", "pkg.b", "pkg.sub", "pkg.sub.c",
                                                  "pkg.sub.d", "pkg.e"}
    assert _sources.closure(graph.__getitem__, ["pkg.alone"]) == {"pkg", "pkg.alone"}


def test_the_digest_changes_with_an_edit_within_the_closure_only(tmp_path):
    package = _package(tmp_path, FILES)
    files, graph = _sources.module_files(package), _sources.import_graph(package)
    reach = _sources.closure(graph, ["pkg.a"])
    before = _sources.files_digest(files, reach)
    (package / "alone.py").write_text("import json  # edited\n")
    assert _sources.files_digest(files, reach) == before
    (package / "e.py").write_text("late = 3\n")
    assert _sources.files_digest(files, reach) != before


def test_this_package_closures():
    """The kernels do not reach the report, and a stage reaches what it runs (checked against the graph)."""
    graph = _sources.import_graph(_sources.PACKAGE_DIR)
    dynamics = _sources.package_closure("pipeline.physics.dynamics")
    assert dynamics == _sources.closure(graph, ["pipeline.physics.dynamics"])
    assert "pipeline.physics.friction" in dynamics and "pipeline" in dynamics
    assert not any(name.startswith(("pipeline.report", "pipeline.stages", "pipeline.scene")) for name in dynamics)
    report = _sources.package_closure("pipeline.stages.report")
    assert {"pipeline.report.figures", "pipeline.stages.common"} <= report  # figures imported where drawn
    assert "pipeline.stages.analyze" not in report  # the report reads the analysis, it does not run it
    assert "pipeline.report.html" not in report and "pipeline.report.html" in _sources.package_closure(
        "pipeline.stages.index")
