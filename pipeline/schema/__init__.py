"""The one schema of the project's inputs: pydantic models, their errors, YAML and dotted paths.

* :mod:`.models` -- the scene (:class:`Scene` and its blocks);
* :mod:`.types` -- the base model (frozen pydantic dataclasses), :func:`validate`, and the
  value types (numbers as people write them);
* :mod:`.errors` -- :class:`SceneError` and the adapter from pydantic's errors to its line;
* :mod:`.yamlio` -- YAML reading that refuses duplicate keys;
* :mod:`.paths` -- the dotted-path setter of ``--set`` and the sweeps;
* :mod:`.walk` -- what a dotted path names in a model.

:mod:`pipeline.scene` loads scenes with them; :mod:`pipeline.audio.settings` and
:mod:`pipeline.studies.sweep` define their own models on the same base.
"""
from .errors import SceneError, from_validation_error
from .models import Scene
from .paths import get_path, set_path, split_path
from .types import Block, as_number, block, validate
from .yamlio import parse_yaml, read_yaml

__all__ = ["Block", "Scene", "SceneError", "as_number", "block", "from_validation_error", "get_path", "parse_yaml",
           "read_yaml", "set_path", "split_path", "validate"]
