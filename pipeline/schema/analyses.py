"""The scene's ``analysis:`` value: which analyses of the analyze stage it asks for."""
from .errors import SceneError

#: The analyses of the analyze stage, in the order they run (:mod:`pipeline.analysis.measure`).
ANALYSES = ("forced", "natural", "contact", "rise_fit")


def requested_analyses(scene):
    """The scene's ``analysis:`` list (default: all of :data:`ANALYSES`), validated.

    ``analysis`` may be None, a list of names, or a mapping whose ``run`` is that list.

    Raises
    ------
    SceneError
        ``analysis``: not a list of names, or an unknown name (the message lists the known ones).
    """
    asked = scene.analysis
    if asked is None:
        return ANALYSES
    if isinstance(asked, dict):
        asked = asked.get("run", ANALYSES)
    if not isinstance(asked, (list, tuple)) or not all(isinstance(a, str) for a in asked):
        raise SceneError("analysis", f"expected a list of names, got {asked!r}", f"give a subset of {list(ANALYSES)}")
    for name in asked:
        if name not in ANALYSES:
            raise SceneError("analysis", f"unknown analysis {name!r}", f"give a subset of {list(ANALYSES)}")
    return tuple(a for a in ANALYSES if a in asked)
