"""Reports from a results journal: the paper's tables (Markdown, CSV, LaTeX booktabs), comparisons, contact
landing and PNG plots. Everything is computed from ``journal.jsonl`` alone and ordered as the grid, so reports
are reproducible. Modules: :mod:`.table` (rendering), :mod:`.results` (the journal as read), :mod:`.tables`
(metric tables), :mod:`.plots`.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from ..errors import EvalError
from .results import Results
from .table import Table
from .tables import (
    compare_table,
    differs_table,
    extra_table,
    landing_table,
    swap_table,  # noqa: F401
    tilt_table,
)

#: Default reference fingertip of the comparison tables.
REFERENCE = "stock"
#: Kind of the report folder (ownership marker, see :mod:`fingertips.common`).
REPORT_KIND = "eval report"

NOTES = (
    "Rot = mean cumulative turns about the task axis (positive = the commanded direction); Std = their "
    "sample standard deviation (n - 1); Best = max |turns|; TTT = mean duration (s, capped); TTFT = mean time "
    "to the first full turn in the task direction (s, over the episodes that made one); SR = held >= 10 s "
    "and >= 0.15 turns. Landing = fraction of fingertip-object contact time on each region of the fingertip "
    "(designed patch, distal end, sides, back). Comparisons are unpaired: every fingertip starts from its "
    "own grasp cache, and the tips also differ in mass (table `differs`)."
)


def tables(out_dir, reference: str = REFERENCE) -> list[Table]:
    """Every report table of the run in ``out_dir``: swap, per_tilt, extra, landing, differs, compare (when the
    reference fingertip ran), then per cell swap_<object>_<tilt>, landing_<object>_<tilt> and compare_<...>."""
    res = Results(out_dir)
    if not res.episodes:
        raise EvalError(f"no finished episodes in {out_dir}")
    out = [swap_table(res), tilt_table(res), extra_table(res), landing_table(res), differs_table(res)]
    cmp = compare_table(res, reference)
    if cmp is not None:
        out.append(cmp)
    for o, t in res.cells():
        sel = {"obj": o, "tilt": t}
        out.append(
            swap_table(
                res, sel, name=f"swap_{o}_{t:g}", title=f"Fingertip swap under a fixed policy: {o}, palm tilt {t:g}°"
            )
        )
        out.append(
            landing_table(res, name=f"landing_{o}_{t:g}", title=f"Contact landing: {o}, palm tilt {t:g}°", **sel)
        )
        c = compare_table(
            res,
            reference,
            name=f"compare_{o}_{t:g}",
            title=f"Each fingertip minus {reference}: {o}, palm tilt {t:g}°",
            **sel,
        )
        if c is not None:
            out.append(c)
    return out


def episodes_csv(res: Results) -> str:
    """One row per episode: key, cell, seed, the headline metrics and the patch fraction."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "key",
            "fingertip",
            "object",
            "tilt",
            "index",
            "seed",
            "rot_turns",
            "duration",
            "termination",
            "success",
            "ttft",
            "drift",
            "q_mean",
            "patch_fraction",
        ]
    )
    for e in res.episodes:
        s = e["summary"]
        land = (s.get("landing") or {}).get("patch_fraction")
        w.writerow(
            [
                e["key"],
                e["tip"],
                e["object"],
                f"{float(e['tilt']):g}",
                e["index"],
                e["seed"],
                f"{s['rot_turns']:.6g}",
                f"{s['duration']:.6g}",
                s["termination"],
                int(s["success"]),
                "" if s.get("ttft") is None else f"{s['ttft']:.6g}",
                f"{s.get('drift', 0.0):.6g}",
                f"{s.get('q_mean', 0.0):.6g}",
                "" if land is None else f"{land:.6g}",
            ]
        )
    return buf.getvalue()


def write_report(out_dir, with_plots: bool = True, reference: str = REFERENCE, strip_frames: int = 6) -> list[Path]:
    """Write ``report/`` in ``out_dir``: <table>.md/.csv/.tex, report.md (all tables), episodes.csv, plots, and
    when the run has rendered videos (``OUT/videos/``) their time-lapse strips of ``strip_frames`` frames in
    ``report/strips/`` (:mod:`.strips`; decoded from the MP4 files, no GL). An existing ``report/`` is replaced
    only if it is an unchanged report tipcast wrote."""
    from fingertips.common import atomic_dir

    out_dir = Path(out_dir)
    tabs = tables(out_dir, reference)
    res = Results(out_dir)
    cfg = res.config
    with atomic_dir(out_dir / "report", kind=REPORT_KIND, what="OUT") as tmp:
        policies = ", ".join(sorted({str(e.get("policy", cfg["policy"])) for e in res.episodes}))
        md = [
            "# tipcast evaluation report",
            "",
            f"Policy `{cfg['policy']}` ({policies}); {len(res.episodes)} episodes; cap {res.cap:g} s; "
            f"seed {cfg.get('seed', 0)}. {NOTES}",
            "",
        ]
        for t in tabs:
            (tmp / f"{t.name}.md").write_text(t.markdown())
            (tmp / f"{t.name}.csv").write_text(t.csv())
            (tmp / f"{t.name}.tex").write_text(t.latex())
            md += [t.markdown(), ""]
        (tmp / "episodes.csv").write_text(episodes_csv(res))
        if with_plots:
            from .plots import write_plots

            write_plots(res, tmp)
            md += [
                "![SR and Rot per fingertip](sr_rot.png)",
                "",
                "*SR as k/n and mean Rot per fingertip and object, tilts pooled, with 95 % intervals (method and n "
                "in the figure; no Rot interval below 5 episodes, every episode's Rot in grey).*",
                "",
                "![SR and Rot per tilt](per_tilt.png)",
                "",
                "![Contact landing per fingertip](landing.png)",
                "",
                "*Contact time (s per 1.5 mm bin) on each fingertip in its tip frame, palmar face above side view; "
                "dashed: the tip's own patch region (the stock tip's is the cap its patch fraction counts).*",
                "",
            ]
        from .strips import write_strips

        strips = write_strips(out_dir, tmp, strip_frames)
        if strips:
            md += ["## Time-lapse strips of the rendered episodes", ""]
            first = sorted(strips, key=lambda p: (not p.stem.startswith("compare_"), p.name))  # comparisons first
            md += [f"![{p.stem}](strips/{p.name})" for p in first]
            md += [""]
        (tmp / "report.md").write_text("\n".join(md))
    return sorted((out_dir / "report").iterdir())


def load_results(out_dir) -> tuple[dict, list[dict]]:
    """(grid config, episode records in grid order) from ``out_dir/journal.jsonl``."""
    res = Results(out_dir)
    return res.config, res.episodes


__all__ = ["REFERENCE", "Results", "Table", "load_results", "tables", "write_report"]
