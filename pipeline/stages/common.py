"""What every stage shares: the scene keys it reads, input digests, output folders."""
import hashlib
import json
import re
import tempfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from .._sources import closure_digest
from ..io import OutputError, read_json

#: The scene keys each stage reads; ``dvc.yaml`` lists the same under each stage's params,
#: so changing an audio setting reruns render and report and nothing upstream.
STAGE_KEYS = {
    "simulate": ("model", "disk", "g", "dissipation", "initial", "t_end", "friction", "contact", "solver", "plate"),
    "analyze": ("mu", "analysis"),
    "render": ("audio",),
}


# The layout of a run folder (data/<scene>/): one name per stage output.
TRAJECTORY = "trajectory.npz"   # simulate
RUN = "run.json"                # simulate, its completion mark
TRACKS = "analysis.npz"         # analyze
SUMMARY = "analysis.json"       # analyze, its completion mark
PLOT = "tracks.csv"             # analyze, the DVC plot
AUDIO_DIR = "audio"             # render: the WAVs, one DVC output whatever kinds a scene asks for
AUDIO = "audio.json"            # render, its completion mark


def package_version():
    try:
        return version("euler-disk")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


def stage_params(scene_dict, stage):
    """The part of a resolved scene dict that ``stage`` reads."""
    return {key: scene_dict.get(key) for key in STAGE_KEYS[stage]}


def stage_module(stage):
    """The dotted name of the module of ``stage`` (``"simulate"`` -> ``pipeline.stages.simulate``)."""
    return f"{__package__}.{stage}"


def code_digest(stage):
    """Digest of the code ``stage`` runs: the modules its module reaches through imports.

    :mod:`pipeline._sources` reads them; ``dvc.yaml`` lists the same files as the stage's code deps.
    """
    return closure_digest(stage_module(stage))


def stage_digest(scene_dict, stage, *, upstream="", **extra):
    """Digest of what a stage's outputs depend on: its scene keys, its upstream digest, the code.

    The code is the package version and :func:`code_digest`, so an edit of a module the stage
    runs never leaves an earlier run looking up to date, and an edit of any other leaves it be.
    """
    blob = json.dumps({"stage": stage, "params": stage_params(scene_dict, stage), "upstream": upstream,
                       "extra": extra, "version": package_version(), "source": code_digest(stage)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def simulation_digest(scene, fs):
    """Digest of the simulate stage's inputs: its scene keys, the sample rate, the model ``auto``
    chooses (it also reads the analysis list), the code version."""
    from ..model_choice import choose_model

    return stage_digest(scene.to_dict(), "simulate", fs=fs, model=choose_model(scene)["used"])


def analysis_digest(scene, record):
    """Digest of the analyze stage's inputs: its scene keys and the trajectory's digest (run.json)."""
    return stage_digest(scene.to_dict(), "analyze", upstream=record["input_digest"])


def render_digest(scene, analysis_summary):
    """Digest of the render stage's inputs: the scene's ``audio`` and the analysis' digest."""
    return stage_digest(scene.to_dict(), "render", upstream=analysis_summary.get("input_digest") or "")


#: The files a completion mark of the render stage may name: its WAVs, inside the run folder.
AUDIO_FILE = re.compile(rf"{AUDIO_DIR}/[a-z_]+\.wav")


def read_audio_record(run_dir):
    """``audio.json`` of ``run_dir`` (None when missing or unreadable), its file entries checked.

    Raises
    ------
    pipeline.scene.SceneError
        When an entry names a file the render stage does not write (``audio/<kind>.wav``): a
        record that points elsewhere (``../../etc/hostname``) is never followed; or when a file
        is not the one the record vouches for (:func:`intact`), or the render was made from
        another trajectory than the folder's analysis.
    """
    from ..scene import SceneError

    record = read_json(Path(run_dir) / AUDIO)
    if record is None:
        return None
    for entry in record.get("files", []) if isinstance(record, dict) else [None]:
        path = entry.get("path") if isinstance(entry, dict) else None
        if not (isinstance(path, str) and AUDIO_FILE.fullmatch(path)):
            raise SceneError(str(Path(run_dir) / AUDIO), f"names a file the render stage does not write "
                             f"({path!r})", f"run 'euler-disk render {run_dir}' again")
    if not intact(run_dir, record):
        raise SceneError(str(Path(run_dir) / AUDIO_DIR), "holds files audio.json does not vouch for (missing, "
                         "edited, or from another render)", f"run 'euler-disk render {run_dir}' again")
    analysed = (read_json(Path(run_dir) / SUMMARY) or {}).get("trajectory_digest")
    if record.get("trajectory_digest") != analysed:
        raise SceneError(str(Path(run_dir) / AUDIO), "was rendered from another trajectory than the one analysed "
                         "in the run folder", f"run 'euler-disk render {run_dir}' again")
    return record


def model_used(record):
    """The model a run record's trajectory was simulated with (``model: auto`` resolved)."""
    return (record.get("model") or {}).get("used") or record["scene"].get("model", "flexible")


def recorded_digest(path):
    """The ``input_digest`` recorded in a stage's JSON completion mark, or None."""
    record = read_json(path)
    return record.get("input_digest") if isinstance(record, dict) else None


def file_digest(path):
    """SHA-256 (hex) of the bytes of the file at ``path``."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def vouch(record, out_dir, *names):
    """``record`` with ``files``: the digest of each file ``names`` in ``out_dir`` that the
    completion mark vouches for (the next stage checks them, :func:`read_outputs`)."""
    return {**record, "files": {name: file_digest(Path(out_dir) / name) for name in names}}


def vouched(record):
    """``{file name: SHA-256}`` a completion mark vouches for: its ``files`` mapping (:func:`vouch`),
    or the ``path`` and ``sha256`` of each entry of its ``files`` list (``audio.json``); None when
    it vouches for nothing."""
    files = record.get("files") if isinstance(record, dict) else None
    if isinstance(files, list) and all(isinstance(e, dict) and "sha256" in e for e in files):
        return {entry["path"]: entry["sha256"] for entry in files}
    return files if isinstance(files, dict) else None


def intact(run_dir, record):
    """True when every file ``record`` vouches for (:func:`vouched`) is in ``run_dir`` with that digest."""
    files = vouched(record)
    if files is None:
        return False
    try:
        return all(file_digest(Path(run_dir) / name) == digest for name, digest in files.items())
    except OSError:
        return False


def read_outputs(run_dir, mark, arrays, *, command):
    """``(record, arrays)`` of one stage's outputs in ``run_dir``.

    Parameters
    ----------
    run_dir : path-like
        The run folder.
    mark, arrays : str
        The stage's JSON completion mark and its ``.npz`` (e.g. RUN and TRAJECTORY).
    command : str
        The command that makes them, for the error message.

    Raises
    ------
    pipeline.scene.SceneError
        When either is missing or unreadable, or ``arrays`` is not the file ``mark`` vouches for
        (truncated, edited, or written by another run: :func:`vouch`), naming ``command`` as the fix.
    """
    from ..scene import SceneError

    run_dir = Path(run_dir)
    try:
        record = json.loads((run_dir / mark).read_text())
        digest = (vouched(record) or {}).get(arrays)
        if digest is not None and file_digest(run_dir / arrays) != digest:
            raise SceneError(str(run_dir / arrays), f"is not the file {mark} vouches for (truncated, edited or "
                             "written by another run)", f"run '{command}' again")
        with np.load(run_dir / arrays) as npz:
            data = {name: npz[name] for name in npz.files}
    except SceneError:
        raise
    except (OSError, ValueError) as exc:
        raise SceneError(str(run_dir), f"no complete {mark} and {arrays} ({exc.__class__.__name__}: "
                         f"{getattr(exc, 'strerror', None) or exc})", f"run '{command}' first") from None
    return record, data


def load_run(run_dir):
    """``(signals, record)`` of a simulate stage's output folder, the signals as float64 whatever
    ``solver.precision`` stored; SceneError naming the fix."""
    record, signals = read_outputs(run_dir, RUN, TRAJECTORY, command=f"euler-disk simulate SCENE -o {run_dir}")
    return {name: np.asarray(values, dtype=float) for name, values in signals.items()}, record


def read_run_record(run_dir):
    """``run.json`` of ``run_dir``, or None when there is none; SceneError naming the fix when
    ``trajectory.npz`` is not the file it vouches for (truncated, edited, another run's)."""
    from ..scene import SceneError

    record = read_json(Path(run_dir) / RUN)
    if record is not None and not intact(run_dir, record):
        raise SceneError(str(Path(run_dir) / TRAJECTORY), f"is not the file {RUN} vouches for (missing, truncated, "
                         "edited or written by another run)", f"run 'euler-disk simulate SCENE -o {run_dir}' again")
    return record


def read_analysis(run_dir, record):
    """``(summary, tracks)`` of the analyze stage's outputs in ``run_dir`` (:func:`read_outputs`).

    Raises
    ------
    pipeline.scene.SceneError
        When they are missing or incomplete, or were made from another trajectory than the one
        ``record`` (the folder's ``run.json``) vouches for: an analysis never outlives a re-simulation.
    """
    from ..scene import SceneError

    command = f"euler-disk analyze {run_dir}"
    summary, tracks = read_outputs(run_dir, SUMMARY, TRACKS, command=command)
    made_from = summary.get("trajectory_digest") if isinstance(summary, dict) else None
    if made_from is None or made_from != (vouched(record) or {}).get(TRAJECTORY):
        raise SceneError(str(Path(run_dir) / SUMMARY), "was made from another trajectory than the one in the run "
                         "folder", f"run '{command}' again")
    return summary, tracks


def prepare_output_dir(path):
    """Create ``path`` if needed and check it is writable; return it as a Path."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise OutputError(f"-o {path}: cannot write there ({exc.strerror or exc}); "
                          f"choose a folder you can write to") from None
    return path
