"""The index stage: ``reports/index.html``, the verdicts on the paper's claims
(``reports/claims.json``), a section per scene and the cross-scene tables, with the material
comparisons of every pair of scenes that differ only in E, rho, nu."""
import hashlib
import json
import os
from pathlib import Path

from ..io import atomic_path, folder_lock, read_json, write_json
from .common import (
    AUDIO, RUN, SUMMARY, code_digest, file_digest, intact, load_run, package_version, prepare_output_dir,
    read_analysis, read_audio_record, read_run_record, recorded_digest, vouch,
)
from .report import planned_figures

#: The index stage's completion mark in the report folder: the digest of its inputs and the
#: SHA-256 of each file it wrote, so that a rerun with nothing changed writes nothing.
INDEX = "index.json"


def index_inputs(scenes, data_dir, reports_dir):
    """Digest of what the index of ``scenes`` is made from: the index's code, where the data
    are from the report folder (the page links the WAVs there), and each scene's ``run.json``,
    ``analysis.json`` and ``audio.json`` (which vouch for the trajectory, the tracks and the
    WAVs) as far as they exist."""
    def digest(path):
        return file_digest(path) if path.exists() else None

    marks = {name: {mark: digest(Path(data_dir) / name / mark) for mark in (RUN, SUMMARY, AUDIO)} for name in scenes}
    blob = json.dumps({"scenes": list(scenes), "marks": marks, "data": os.path.relpath(data_dir, reports_dir),
                       "version": package_version(), "source": code_digest("index")}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def run_index(scenes, *, data_dir="data", reports_dir="reports", force=False):
    """Write ``reports_dir/index.html``, ``reports_dir/claims.json`` and the material comparisons.

    Parameters
    ----------
    scenes : sequence of str
        Scene names, in page order; each has ``data_dir/<scene>/`` and ``reports_dir/<scene>/``.
    data_dir, reports_dir : path-like
        Where the stages wrote.
    force : bool
        Write the index even when it is up to date.

    Returns
    -------
    page : pathlib.Path
        The page.
    comparisons : list of dict
        The material comparisons (also written to ``reports_dir/compare/<b>_vs_<a>.json``), or
        None when nothing was written: ``index.json`` records the same inputs
        (:func:`index_inputs`) and every file it vouches for is intact.

    Notes
    -----
    ``claims.json`` is :func:`pipeline.report.claims.paper_claims` of the scenes' run records,
    analyses, trajectories and tracks; the page draws it first.
    """
    data_dir, reports_dir = Path(data_dir), Path(reports_dir)
    prepare_output_dir(reports_dir)
    with folder_lock(reports_dir):
        found = {}
        for name in scenes:  # every input checked against its completion mark, skipped or not
            run_dir = data_dir / name
            run = read_run_record(run_dir)
            if run is not None:
                summary, tracks = read_analysis(run_dir, run) if (run_dir / SUMMARY).exists() else (None, None)
                found[name] = run, summary, tracks, read_audio_record(run_dir)
        digest = index_inputs(scenes, data_dir, reports_dir)
        last = read_json(reports_dir / INDEX)
        if not force and recorded_digest(reports_dir / INDEX) == digest and intact(reports_dir, last):
            return reports_dir / "index.html", None
        # Imported when the index is written: one that is up to date loads no analysis or plotting.
        from ..analysis.material import material_pairs
        from ..report import html
        from ..report.claims import paper_claims
        from .compare import MATERIAL, run_compare

        sections = []
        for name, (run, summary, tracks, audio) in found.items():
            run_dir = data_dir / name
            sections.append({
                "name": name,
                "run": run,
                "analysis": summary,
                "tracks": tracks,
                "trajectory": load_run(run_dir)[0],
                "audio": audio,
                "figures": [(f"{name}/{file}", caption) for file, caption in planned_figures(run_dir)],
                "audio_href": Path(os.path.relpath(run_dir, reports_dir)).as_posix(),
            })
        prepare_output_dir(reports_dir / "compare")  # a DVC output even when no pair qualifies
        named = [(s["name"], s["run"]["scene"]) for s in sections if s["analysis"] is not None]
        compared = [f"compare/{b}_vs_{a}.json" for a, b in material_pairs(named, material=MATERIAL)]
        comparisons = [run_compare(data_dir / a, data_dir / b, reports_dir / "compare" / f"{b}_vs_{a}.json")
                       for a, b in material_pairs(named, material=MATERIAL)]
        runs = {s["name"]: {"run": s["run"], "analysis": s["analysis"],
                            "trajectory": s["trajectory"], "tracks": s["tracks"]}
                for s in sections}
        claims = paper_claims(runs, comparisons=comparisons)
        write_json(reports_dir / "claims.json", claims)
        page = reports_dir / "index.html"
        with atomic_path(page) as tmp:
            tmp.write_text(html.index_page(sections, comparisons, claims=claims))
        write_json(reports_dir / INDEX, vouch({"input_digest": digest}, reports_dir, "index.html", "claims.json",
                                              *compared))
    return page, comparisons

