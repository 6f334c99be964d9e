import copy

import pytest

from pipeline.scene import paper_scene, scene_from_dict


#: A value for :func:`with_changes` that removes the key.
DELETE = object()


def with_changes(base, changes):
    """A deep copy of the mapping ``base`` with ``{dotted.path: value}`` set (DELETE removes the key).

    Unlike ``--set`` this checks nothing, so tests can plant unknown or malformed keys.
    """
    data = copy.deepcopy(base)
    for path, value in changes.items():
        *heads, last = path.split(".")
        node = data
        for head in heads:
            node = node.setdefault(head, {})
        if value is DELETE:
            del node[last]
        else:
            node[last] = value
    return data


def make_scene(name="test", **changes):
    """The paper's pseudosteady scene for 1 s, with nested ``changes`` merged in."""
    return scene_from_dict(paper_scene(**{"t_end": 1.0, **changes}), name=name)


@pytest.fixture
def scene_factory():
    return make_scene
