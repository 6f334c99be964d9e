"""The compare stage: two analyzed runs that differ only in the material -> one JSON."""
from pathlib import Path


from ..analysis.material import compare_material, material_difference
from ..io import write_json
from ..scene import SceneError
from .common import prepare_output_dir, read_analysis, read_run_record

MATERIAL = ("disk.E", "disk.rho", "disk.nu")


def load_analyzed(run_dir):
    """``(scene dict, tracks)`` of an analyzed run folder; SceneError naming the fix."""
    record = read_run_record(run_dir)
    if not isinstance(record, dict) or "scene" not in record:
        raise SceneError(str(run_dir), "no readable run.json", f"run 'euler-disk simulate SCENE -o {run_dir}' first")
    return record["scene"], read_analysis(run_dir, record)[1]


def run_compare(dir_a, dir_b, out_file):
    """Compare the runs in ``dir_a`` and ``dir_b`` and write ``out_file`` (JSON).

    The two scenes may differ only in the disk's material (E, rho, nu) and in t_end;
    anything else is refused, since the comparison would not isolate the material.

    Returns
    -------
    dict
        What :func:`pipeline.analysis.material.compare_material` returns, plus the
        differing fields.
    """
    (scene_a, tracks_a), (scene_b, tracks_b) = load_analyzed(dir_a), load_analyzed(dir_b)
    differ = material_difference(scene_a, scene_b)
    other = [path for path in differ if path not in MATERIAL]
    if other:
        raise SceneError(str(dir_b), f"differs from {dir_a} in {', '.join(other)}, not only in the material",
                         "compare two scenes that differ only in disk.E, disk.rho, disk.nu (and t_end)")
    result = compare_material({"name": Path(dir_a).name, "E": scene_a["disk"]["E"], "tracks": tracks_a},
                              {"name": Path(dir_b).name, "E": scene_b["disk"]["E"], "tracks": tracks_b})
    result["differs_in"] = differ
    out_file = Path(out_file)
    prepare_output_dir(out_file.parent)
    write_json(out_file, result)
    return result
