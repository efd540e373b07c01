"""The perturbation journal: ``OUT/perturb.jsonl``, one line per finished test (fingertip, object, tilt, start
grasp, test, direction or magnitude), the evaluation journal's machinery (:mod:`eval.experiment.journal`) with its
own record checks: appended and fsynced as each start's tests finish, every line validated on read, a partial
last line of a killed run truncated on ``--resume``, the configuration hash guarding ``--resume``.

Line 1 is the header (``config``: :meth:`eval.perturb.spec.PerturbGrid.config`, ``config_hash``); every other line
is ``{"type": "perturb", "key", "tip", "object", "tilt" (deg), "index" (grasp index in the cell), "candidate"
(shared candidate, null when none), "seed", "test" (ramp | impulse | push), "direction", "magnitude" (impulse
N s, push N; null for ramps), "summary": {...}}``; the summary's fields carry their units in their names
(``_n``, ``_nm``, ``_mm``, ``_deg``, ``_s``, ``_n_per_mm``, ``_nm_per_rad``, ``_rel_weight``).
"""

from __future__ import annotations

import math

from ..experiment.journal import JournalKind, check_header, check_in_run, read_journal
from .keys import record_key
from .spec import TESTS, StartTask

JOURNAL_NAME = "perturb.jsonl"

#: Outcomes of one test (``summary.outcome``).
OUTCOMES = ("held", "dropped", "recovered", "offset", "unstable", "no_grasp", "skipped")


def _int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_record(rec: dict) -> str | None:
    """What is wrong with a perturbation record (None if it is what ``tipcast perturb`` journals)."""
    for key in ("key", "tip", "object", "test", "direction"):
        if not isinstance(rec.get(key), str):
            return f"the record has no '{key}' string"
    if not (_number(rec.get("tilt")) and math.isfinite(rec["tilt"])):
        return "the record's 'tilt' is not a number (deg)"
    for key in ("index", "seed"):
        if not _int(rec.get(key)):
            return f"the record's '{key}' is not a non-negative integer"
    if rec.get("candidate") is not None and not _int(rec["candidate"]):
        return "the record's 'candidate' is not a non-negative integer or null"
    if rec["test"] not in TESTS:
        return f"the record's test {rec['test']!r} is not one of {', '.join(TESTS)}"
    mag = rec.get("magnitude")
    if mag is not None and not (_number(mag) and math.isfinite(mag) and mag >= 0):
        return "the record's 'magnitude' is not a non-negative number or null"
    start = StartTask(rec["tip"], rec["object"], rec["tilt"], rec["index"])
    if rec["key"] != record_key(start, rec["test"], rec["direction"], mag):
        return f"the record's key {rec['key']!r} does not match its fields"
    s = rec.get("summary")
    if not isinstance(s, dict):
        return "the record has no 'summary' object"
    if s.get("outcome") not in OUTCOMES:
        return f"the record's summary.outcome is not one of {', '.join(OUTCOMES)}"
    return None


def check_perturb_header(rec: dict) -> str | None:
    """What is wrong with a perturbation journal's header (None if it is what ``tipcast perturb`` writes)."""
    problem = check_header(rec)
    if problem is None and rec["config"].get("kind") != "perturb":
        problem = "the header's config is not a perturbation run's (config.kind is not 'perturb')"
    if problem is None and not isinstance(rec["config"].get("perturb"), dict):
        problem = "the header has no config.perturb object"
    return problem


#: The perturbation journal (:class:`eval.experiment.journal.JournalKind`).
PERTURB = JournalKind(
    JOURNAL_NAME, "perturb", "test record", "tipcast perturb", check_perturb_header, check_record, check_in_run
)


def read_perturb(path) -> tuple[dict | None, list[dict]]:
    """(header, records) of the perturbation journal in folder ``path`` (or that file); EvalError on damage."""
    return read_journal(path, PERTURB)
