"""The perturbation report, from the journal alone, into ``OUT/report/`` (byte-identical for the same journal):

- ``ramps.md`` / ``ramps.csv``: per object, tilt, direction and fingertip: n grasps, threshold (N or N m, and x the
  object's weight for forces) with its 95 % CI, how many ramps slid / held to the maximum (censored), drop load,
  small-load stiffness (N/mm or N m/rad) with CIs;
- ``differ.md``: per object, tilt and direction, every pair of fingertips whose paired threshold difference
  (same start grasps) has a CI that excludes 0, with n pairs;
- ``impulses.md``, ``pushes.md``: recovered / dropped rates (Wilson CIs), peak and residual displacement; time to
  drop, turns and rotation kept per push magnitude (N and x weight);
- ``direction_<object>.png`` (one polar plot per fingertip: threshold vs push direction in the X_c-Y_c plane, a
  line per tilt), ``direction_<object>_<tilt>.png`` (the fingertips overlaid), ``curves_<object>_<tilt>.png``
  (load-displacement curves along the contact axes), ``pushes_<object>.png``;
- ``report.md``: the paper's hypothesis and whether the simulation supports it, with n, and the contact-level
  ramps (:mod:`.contact`) beside the hand-level ones when they were run (``contact.json`` in the run folder).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .frames import direction
from .journal import read_perturb
from .summary import HYPOTHESIS_TEXT, Cell, Summary

REPORT_KIND = "perturb report"


def _f(v, nd: int = 2) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{nd}f}"


def _ci(mean: float, lo: float, hi: float, nd: int = 2) -> str:
    if not math.isfinite(mean):
        return "-"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return _f(mean, nd)
    return f"{mean:.{nd}f} [{lo:.{nd}f}, {hi:.{nd}f}]"


def load_summary(out) -> Summary:
    header, records = read_perturb(out)
    if header is None:
        from ..errors import EvalError

        raise EvalError(f"the perturbation journal in {out} has no header line")
    return Summary(header, records)


def ramp_rows(s: Summary) -> list[dict]:
    """One row per (object, tilt, direction, fingertip) of the ramps."""
    rows = []
    for cell in s.cells("ramp"):
        d = direction(cell.direction)
        w = s.weights.get(cell.obj)
        for tip in s.tips:
            if not s.raw(cell, tip):
                continue
            n, m, lo, hi = s.mean(cell, tip, "threshold")
            _nd, dm, dlo, dhi = s.mean(cell, tip, "drop")
            _ns, km, klo, khi = s.mean(cell, tip, "stiffness")
            rows.append(
                {
                    "object": cell.obj,
                    "tilt_deg": cell.tilt,
                    "direction": cell.direction,
                    "angle_deg": d.angle_deg,
                    "unit": d.unit,
                    "stiffness_unit": "N m/rad" if d.torque else "N/mm",
                    "tip": tip,
                    "n": n,
                    "threshold": m,
                    "threshold_lo": lo,
                    "threshold_hi": hi,
                    "threshold_rel_weight": m / w if w and not d.torque else math.nan,
                    "slid": len(s.values(cell, tip, "slip")),
                    "censored": s.n_censored(cell, tip),
                    "unstable": s.n_unstable(cell, tip),
                    "drop": dm,
                    "drop_lo": dlo,
                    "drop_hi": dhi,
                    "stiffness": km,
                    "stiffness_lo": klo,
                    "stiffness_hi": khi,
                }
            )
    return rows


def ramps_md(s: Summary, rows: list[dict]) -> str:
    out = [
        "# Ramps: threshold, drop load and stiffness per fingertip (mean over start grasps, 95 % CI)",
        "",
        "Threshold = slip load (first sustained sliding at the fingertip contacts), else the drop load (left the "
        "displacement bound), else the maximum load (held: censored, a lower bound). Loads in N (forces along the "
        "contact axes) or N m (torques about them); x W = relative to the object's weight.",
        "",
    ]
    key = None
    for r in rows:
        k = (r["object"], r["tilt_deg"])
        if k != key:
            key = k
            out += _tilt_section(
                r["object"],
                r["tilt_deg"],
                "| direction | fingertip | n | threshold | x W | slid | censored | drop load | stiffness |",
            )
        st = r["stiffness_unit"]
        out.append(
            f"| {r['direction']} ({r['unit']}) | {r['tip']} | {r['n']} | "
            f"{_ci(r['threshold'], r['threshold_lo'], r['threshold_hi'], 3 if r['unit'] == 'N m' else 2)} | "
            f"{_f(r['threshold_rel_weight'], 0)} | {r['slid']} | {r['censored']} | "
            f"{_ci(r['drop'], r['drop_lo'], r['drop_hi'], 3 if r['unit'] == 'N m' else 2)} | "
            f"{_ci(r['stiffness'], r['stiffness_lo'], r['stiffness_hi'], 2)} {st} |"
        )
    return "\n".join(out) + "\n"


def _tilt_section(obj: str, tilt: float, columns: str) -> list[str]:
    """The heading of one (object, palm tilt in deg) section and its table's header row ``columns`` and rule."""
    return ["", f"## {obj}, palm tilt {tilt:g} deg", "", columns, "|" + "---|" * (columns.count("|") - 1)]


def ramps_csv(rows: list[dict]) -> str:
    cols = [
        "object",
        "tilt_deg",
        "direction",
        "angle_deg",
        "unit",
        "tip",
        "n",
        "threshold",
        "threshold_lo",
        "threshold_hi",
        "threshold_rel_weight",
        "slid",
        "censored",
        "unstable",
        "drop",
        "drop_lo",
        "drop_hi",
        "stiffness",
        "stiffness_lo",
        "stiffness_hi",
        "stiffness_unit",
    ]
    lines = [",".join(cols)]
    for r in rows:
        vals = []
        for c in cols:
            v = r[c]
            vals.append(
                ""
                if v is None or (isinstance(v, float) and not math.isfinite(v))
                else f"{v:.6g}"
                if isinstance(v, float)
                else str(v)
            )
        lines.append(",".join(vals))
    return "\n".join(lines) + "\n"


def differ_md(s: Summary) -> str:
    out = [
        "# Which fingertips differ, per push direction (paired by start grasp)",
        "",
        "Every pair of fingertips whose paired threshold difference (a - b over the start grasps both played: the "
        "same candidate, seed and pushes) has a bootstrap 95 % CI that excludes 0. n = pairs; p = sign-flip "
        "permutation test. Directions with no such pair say so.",
        "",
    ]
    for cell in s.cells("ramp"):
        d = direction(cell.direction)
        tips = [t for t in s.tips if s.raw(cell, t)]
        found = []
        npairs = []
        for i, a in enumerate(tips):
            for b in tips[i + 1 :]:
                c = s.paired(cell, a, b, "threshold")
                npairs.append(c.n)
                if c.separates:
                    hi, lo = (a, b) if c.diff > 0 else (b, a)
                    found.append(
                        f"{hi} > {lo} by {abs(c.diff):.3g} {d.unit} [{min(abs(c.lo), abs(c.hi)):.3g}, "
                        f"{max(abs(c.lo), abs(c.hi)):.3g}] (n {c.n}, p {c.p:.3g})"
                    )
        lo_n, hi_n = min(npairs, default=0), max(npairs, default=0)
        head = f"- **{cell.obj}, {cell.tilt:g} deg, {cell.direction}** (pairs of n {lo_n}-{hi_n}): "
        out.append(head + ("; ".join(found) if found else "no pair differs beyond its CI"))
    return "\n".join(out) + "\n"


def impulses_md(s: Summary) -> str:
    out = [
        "# Impulses: one 50 ms force pulse, then 1 s of the hold",
        "",
        "Recovered: residual offset <= the recover distance; dropped: the object left the bound or the grasp. "
        "Rates with Wilson 95 % intervals; peak / residual CoM displacement (mm), means over the grasps.",
        "",
    ]
    key = None
    for cell in s.cells("impulse"):
        k = (cell.obj, cell.tilt)
        if k != key:
            key = k
            out += _tilt_section(
                cell.obj,
                cell.tilt,
                "| direction | impulse (N s) | force (N, x W) | fingertip | n | recovered | dropped | peak (mm) | "
                "residual (mm) |",
            )
        for tip in s.tips:
            raw = s.raw(cell, tip)
            if not raw:
                continue
            one = next(iter(raw.values()))
            n, r, rlo, rhi = s.mean(cell, tip, "recovered")
            _n, dr, dlo, dhi = s.mean(cell, tip, "dropped")
            _n2, pk, _a, _b = s.mean(cell, tip, "peak_mm")
            _n3, rs, _c, _d = s.mean(cell, tip, "residual_mm")
            force = f"{one.get('force_n', 0):.3g}, {_f(one.get('force_rel_weight'), 0)}"
            rec = _ci(100 * r, 100 * rlo, 100 * rhi, 0)
            dro = _ci(100 * dr, 100 * dlo, 100 * dhi, 0)
            out.append(
                f"| {cell.direction} | {cell.magnitude:g} | {force} | {tip} | {n} | {rec} % | {dro} % | "
                f"{_f(pk)} | {_f(rs)} |"
            )
    return "\n".join(out) + "\n"


def pushes_md(s: Summary) -> str:
    out = [
        "# Random pushes while the gait turns the object",
        "",
        "The paper's pushes (a new random force every 0.05 s with the push probability, decaying by 0.9), M in N "
        "and x the object's weight. Dropped rate (Wilson 95 %), median time to drop of the dropped episodes (s), "
        "turns (mean [95 % CI]) and rotation kept = turns / the same grasp's unpushed turns (mean [95 % CI]).",
        "",
    ]
    key = None
    for cell in s.cells("push"):
        k = (cell.obj, cell.tilt)
        if k != key:
            key = k
            columns = "| M (N) | x W | fingertip | n | dropped | time to drop (s) | turns | rotation kept |"
            out += _tilt_section(cell.obj, cell.tilt, columns)
        w = s.weights.get(cell.obj)
        for tip in s.tips:
            if not s.raw(cell, tip):
                continue
            n, dr, dlo, dhi = s.mean(cell, tip, "dropped")
            ttd = list(s.values(cell, tip, "time_to_drop_s").values())
            _n, rt, rlo, rhi = s.mean(cell, tip, "rot_turns")
            _k, kp, klo, khi = s.mean(cell, tip, "rot_kept")
            out.append(
                f"| {cell.magnitude:g} | {_f(cell.magnitude / w if w else math.nan, 1)} | {tip} | {n} | "
                f"{_ci(100 * dr, 100 * dlo, 100 * dhi, 0)} % | {_f(float(np.median(ttd)) if ttd else None, 1)} | "
                f"{_ci(rt, rlo, rhi)} | {_ci(kp, klo, khi)} |"
            )
    return "\n".join(out) + "\n"


def hypothesis_md(s: Summary) -> list[str]:
    """The report's verdict lines on the paper's hypothesis."""
    out = [
        "## The paper's hypothesis",
        "",
        f"The contact-geometry prior: {HYPOTHESIS_TEXT}. Tested here on the ramp thresholds, paired by start "
        "grasp (a - b over the grasps both tips played), at every palm tilt of the run, along +Y_c and -Y_c "
        "(off-axis) and +X_c and -X_c (task-aligned).",
        "",
        "| object | tilt | direction | verdict | aligned-sphere | aligned-orth | flat-sphere | flat-orth | "
        "aligned-flat | sphere-orth |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for obj in s.objects:
        for tilt in s.tilts:
            for dname in ("+Y", "-Y"):
                h = s.hypothesis(obj, tilt, dname)
                if h["verdict"] == "not run":
                    continue
                verdicts.append(h["verdict"])
                cells = []
                for r in h["rows"]:
                    c = r["cmp"]
                    mark = "**" if c.separates else ""
                    cells.append(f"{mark}{c.diff:+.2f} [{c.lo:+.2f}, {c.hi:+.2f}]{mark} n {c.n}")
                out.append(f"| {obj} | {tilt:g} | {dname} | {h['verdict']} | " + " | ".join(cells) + " |")
    out += ["", "Bold: the CI excludes 0. X_c (task-aligned) thresholds among the cast tips:", ""]
    for obj in s.objects:
        for tilt in s.tilts:
            for dname in ("+X", "-X"):
                x = s.x_similar(obj, tilt, dname)
                if len(x["tips"]) < 2:
                    continue
                if x["similar"]:
                    out.append(f"- {obj}, {tilt:g} deg, {dname}: similar (no pair of {', '.join(x['tips'])} differs)")
                else:
                    pairs = "; ".join(
                        f"{a} - {b} {c.diff:+.2f} [{c.lo:+.2f}, {c.hi:+.2f}] n {c.n}" for a, b, c in x["differ"]
                    )
                    out.append(f"- {obj}, {tilt:g} deg, {dname}: differ: {pairs}")
    if verdicts:
        counts = {v: verdicts.count(v) for v in ("supported", "partly", "not resolved", "contradicted")}
        overall = (
            "supports"
            if counts["supported"] == len(verdicts)
            else "contradicts"
            if counts["contradicted"] and not (counts["supported"] or counts["partly"])
            else "does not support"
        )
        out += [
            "",
            f"**Verdict: the simulation {overall} the hypothesis** over {len(verdicts)} (tilt, Y_c direction) "
            f"tests: {', '.join(f'{k} {v}' for k, v in counts.items() if v)}.",
        ]
    else:
        out += ["", "Not tested: the run lacks aligned, flat, sphere or orth, or the +-Y_c ramps."]
    return out


def report_md(s: Summary, out_dir: Path) -> str:
    cfg = s.config
    t = cfg["perturb"]
    lines = [
        "# Disturbance rejection: controlled pushes on the held object",
        "",
        f"Fingertips {', '.join(s.tips)}; objects {', '.join(s.objects)} (weight "
        + ", ".join(f"{o} {w:.3f} N" for o, w in s.weights.items())
        + f"); palm tilts {', '.join(f'{x:g}' for x in s.tilts)} deg; {cfg['episodes']} start grasps per cell (dealt "
        f"from the shared candidates as tipcast eval deals them, seed {cfg['seed']}); hold policy {cfg['policy']}, "
        f"push policy {cfg['push_policy']}; tests {', '.join(t['tests'])}.",
        "",
        "Contact frame of the task: X_c = rolling direction along the fingers (+z of the hand frame), Y_c = the "
        "object's axis (off-axis; the task axis, -y), Z_c = into the palm (-x). Wrenches through MuJoCo's "
        "xfrc_applied at the object's CoM.",
        "",
        f"Ramps: {t['ramp']['rate']:g} N/s up to {t['ramp']['max_force']:g} N (torques {t['ramp']['torque_rate']:g} "
        f"N m/s up to {t['ramp']['max_torque']:g} N m); bound {t['ramp']['bound'] * 1e3:g} mm / "
        f"{math.degrees(t['ramp']['bound_angle']):g} deg; slip = weighted tangential slip speed at the fingertip "
        f"contacts >= {t['ramp']['slip_speed'] * 1e3:g} mm/s for >= {t['ramp']['slip_sustain']:g} s.",
        "",
    ]
    lines += hypothesis_md(s)
    contact = out_dir / "contact.json"
    if contact.is_file():
        from .contact import beside_md

        lines += ["", *beside_md(json.loads(contact.read_text(encoding="utf-8")), s)]
    lines += [
        "",
        "Files: `ramps.md` / `ramps.csv` (thresholds, drop loads, stiffness with CIs), `differ.md` (which tips "
        "differ per direction), `impulses.md`, `pushes.md`, `direction_*.png` (polar plots), `curves_*.png`, "
        "`pushes_*.png`.",
    ]
    return "\n".join(lines) + "\n"


def write_report(out, with_plots: bool = True) -> list[Path]:
    """Write ``out/report/`` from ``out/perturb.jsonl`` (replacing a report tipcast wrote); returns its files."""
    from fingertips.common import atomic_dir

    out = Path(out)
    s = load_summary(out)
    rows = ramp_rows(s)
    files: dict[str, bytes] = {
        "report.md": report_md(s, out).encode(),
        "ramps.md": ramps_md(s, rows).encode(),
        "ramps.csv": ramps_csv(rows).encode(),
        "differ.md": differ_md(s).encode(),
        "impulses.md": impulses_md(s).encode(),
        "pushes.md": pushes_md(s).encode(),
    }
    if with_plots:
        from .plots import plots

        files.update(plots(s))
    with atomic_dir(out / "report", kind=REPORT_KIND, what="OUT") as tmp:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
    return [out / "report" / name for name in sorted(files)]


__all__ = ["REPORT_KIND", "Cell", "load_summary", "write_report"]
