"""euler-disk: acoustic analysis pipeline for the deformable Euler disk.

Public API, re-exported on purpose::

    scene = pipeline.load_scene("pseudosteady")
    trajectory = pipeline.simulate(scene)

The names are looked up on first use, so that importing a module of the package imports
only what that module needs (:mod:`pipeline._sources` reads the same imports to key the
caches: a module reached by ``import pipeline`` alone would count as a source of every one).
"""
import importlib

_EXPORTS = {"Scene": "scene", "SceneError": "scene", "load_scene": "scene",
            "Trajectory": "simulation", "simulate": "simulation"}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
