"""The folder a sweep writes (``tipcast sweep --out OUT``) and the checks made on it before any work.

Layout::

    OUT/sweep.json                  the sweep's configuration and its hash (written first; guards --resume)
    OUT/study.journal               Optuna JournalStorage file (--search only; parallel- and resume-safe)
    OUT/points/<name>/journal.jsonl one evaluation journal per feasible point (a tipcast eval run folder)
    OUT/report/                     heat maps, prior maps, points.csv/json, summary.md/.tex (kind "sweep report")
    OUT/best/                       the chosen design: fingertip/, molds/, hand/ (kind "sweep best")

``report/`` and ``best/`` are replaced only when tipcast wrote them and nothing in them changed.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

from fingertips.common import atomic_write_bytes, json_bytes

from ..errors import EvalError

SWEEP_FILE = "sweep.json"
STUDY_FILE = "study.journal"
POINTS_DIR = "points"
REPORT_DIR = "report"
BEST_DIR = "best"
REPORT_KIND = "sweep report"
BEST_KIND = "sweep best"


def _regular_or_absent(path: Path, what: str = "⟦out⟧") -> None:
    if os.path.lexists(path) and not stat.S_ISREG(os.lstat(path).st_mode):
        raise EvalError(
            f"{what}: {path} is not a regular file; valid: the {path.name} tipcast sweep writes (move "
            "it away or choose another ⟦out⟧)"
        )


def read_header(out: Path) -> dict | None:
    """OUT/sweep.json as a dict (None when absent); EvalError when it is damaged."""
    path = Path(out) / SWEEP_FILE
    if not os.path.lexists(path):
        return None
    _regular_or_absent(path)
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise EvalError(
            f"{path} is damaged ({type(exc).__name__}); valid: the sweep.json tipcast sweep writes "
            "(move it away or choose another ⟦out⟧)"
        ) from None
    if (
        not isinstance(doc, dict)
        or not isinstance(doc.get("config"), dict)
        or not isinstance(doc.get("config_hash"), str)
    ):
        raise EvalError(f"{path} is not a tipcast sweep header; valid: the sweep.json tipcast sweep writes")
    return doc


def _first_difference(a: dict, b: dict, prefix: str = "") -> str:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            if isinstance(a.get(k), dict) and isinstance(b.get(k), dict):
                return _first_difference(a[k], b[k], f"{prefix}{k}.")
            return f"{prefix}{k}"
    return "?"


def check_out(spec, out, resume: bool) -> Path:
    """Check, before anything is written, that ``out`` can hold this sweep: a new sweep needs a folder without
    one; ``resume`` needs the same sweep there (same configuration hash). Raises EvalError / PathError."""
    from fingertips.common import check_out_dir, check_replaceable

    out = check_out_dir(out, "⟦out⟧")
    header = read_header(out)
    if header is None:
        if resume:
            raise EvalError(
                f"⟦resume⟧: {out} holds no sweep (no {SWEEP_FILE}); valid: the ⟦out⟧ of an earlier "
                "tipcast sweep, or leave out ⟦resume⟧"
            )
        for name in (POINTS_DIR, STUDY_FILE):
            if os.path.lexists(out / name):
                raise EvalError(
                    f"⟦out⟧: {out / name} exists without a {SWEEP_FILE}; valid: a folder without a "
                    "foreign sweep (move it away or choose another ⟦out⟧)"
                )
    else:
        if not resume:
            raise EvalError(f"⟦out⟧: {out} already holds a sweep; pass ⟦resume⟧ to continue it or choose another ⟦out⟧")
        if header["config_hash"] != spec.config_hash():
            what = _first_difference(header["config"], json.loads(json_bytes(spec.config())))
            raise EvalError(
                f"⟦resume⟧: {out / SWEEP_FILE} was written by another sweep (its {what} differs); "
                "valid: the same options as that sweep, or another ⟦out⟧"
            )
    points = out / POINTS_DIR
    if os.path.lexists(points) and (os.path.islink(points) or not os.path.isdir(points)):
        raise EvalError(f"⟦out⟧: {points} is not a folder; valid: the points/ folder tipcast sweep writes")
    _regular_or_absent(out / STUDY_FILE)
    check_replaceable(out / REPORT_DIR, REPORT_KIND, "⟦out⟧")
    check_replaceable(out / BEST_DIR, BEST_KIND, "⟦out⟧")
    return out


def write_header(spec, out: Path) -> None:
    """Write OUT/sweep.json (atomically) unless it is there already."""
    path = Path(out) / SWEEP_FILE
    if os.path.lexists(path):
        return
    Path(out).mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(
        path,
        json_bytes({"schema": spec.config()["schema"], "config": spec.config(), "config_hash": spec.config_hash()}),
    )


def point_dir(out: Path, name: str) -> Path:
    return Path(out) / POINTS_DIR / name
