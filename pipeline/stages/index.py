"""The index stage: ``reports/index.html``, the verdicts on the paper's claims
(``reports/claims.json``), a section per scene and the cross-scene tables, with the material
comparisons of every pair of scenes that differ only in E, rho, nu."""
import os
from pathlib import Path

from ..io import atomic_path, folder_lock, write_json
from ..analysis.material import material_pairs
from ..report import html
from ..report.claims import paper_claims
from .analyze import load_run
from .common import RUN, SUMMARY, prepare_output_dir, read_analysis, read_audio_record
from .compare import MATERIAL, run_compare
from .report import planned_figures


def run_index(scenes, *, data_dir="data", reports_dir="reports"):
    """Write ``reports_dir/index.html``, ``reports_dir/claims.json`` and the material comparisons.

    Parameters
    ----------
    scenes : sequence of str
        Scene names, in page order; each has ``data_dir/<scene>/`` and ``reports_dir/<scene>/``.
    data_dir, reports_dir : path-like
        Where the stages wrote.

    Returns
    -------
    page : pathlib.Path
        The page.
    comparisons : list of dict
        The material comparisons (also written to ``reports_dir/compare/<b>_vs_<a>.json``).

    Notes
    -----
    ``claims.json`` is :func:`pipeline.report.claims.paper_claims` of the scenes' run records,
    analyses, trajectories and tracks; the page draws it first.
    """
    data_dir, reports_dir = Path(data_dir), Path(reports_dir)
    prepare_output_dir(reports_dir)
    with folder_lock(reports_dir):
        sections = []
        for name in scenes:
            run_dir = data_dir / name
            if not (run_dir / RUN).exists():
                continue
            trajectory, run = load_run(run_dir)  # checked against the digest run.json vouches for
            summary, tracks = read_analysis(run_dir, run) if (run_dir / SUMMARY).exists() else (None, None)
            sections.append({
                "name": name,
                "run": run,
                "analysis": summary,
                "tracks": tracks,
                "trajectory": trajectory,
                "audio": read_audio_record(run_dir),
                "figures": [(f"{name}/{file}", caption) for file, caption in planned_figures(run_dir)],
                "audio_href": Path(os.path.relpath(run_dir, reports_dir)).as_posix(),
            })
        prepare_output_dir(reports_dir / "compare")  # a DVC output even when no pair qualifies
        named = [(s["name"], s["run"]["scene"]) for s in sections if s["analysis"] is not None]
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
    return page, comparisons

