"""The docs stage: the study results in ``reports/`` -> ``docs/benchmarks.md`` and the README's headline."""
from pathlib import Path

from ..io import atomic_path, read_json
from ..report.docs import HEADLINE_BEGIN, HEADLINE_END, benchmarks_page, headline, with_headline
from ..scene import SceneError

BENCH = Path("reports/bench/work_precision.json")
STRESS = Path("reports/stress/summary.json")
PAGE = Path("docs/benchmarks.md")
README = Path("README.md")


def run_docs(root=".", *, check=False):
    """Write (or check) the generated docs of the project at ``root``.

    Parameters
    ----------
    root : path-like
        The project folder (holds ``reports/``, ``docs/`` and ``README.md``).
    check : bool, keyword-only
        Write nothing; only report which files differ from what the studies say.

    Returns
    -------
    list of pathlib.Path
        The files that were (``check``: would be) changed.

    Raises
    ------
    SceneError
        A study result is missing or unreadable, or the README lacks its headline markers.
    """
    root = Path(root)
    results = {}
    for path, command in ((BENCH, "euler-disk bench"), (STRESS, "euler-disk stress")):
        results[path] = read_json(root / path)
        if results[path] is None:
            raise SceneError(str(root / path), "missing or unreadable", f"run '{command}' first")
    bench, stress = results[BENCH], results[STRESS]
    readme = (root / README).read_text()
    try:
        wanted = {PAGE: benchmarks_page(bench, stress), README: with_headline(readme, headline(bench, stress))}
    except ValueError:
        raise SceneError(str(root / README), "no generated headline block",
                         f"put the lines {HEADLINE_BEGIN!r} and {HEADLINE_END!r} where it goes") from None
    changed = []
    for path, text in wanted.items():
        target = root / path
        if target.exists() and target.read_text() == text:
            continue
        changed.append(path)
        if not check:
            target.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(target) as tmp:
                tmp.write_text(text)
    return changed
