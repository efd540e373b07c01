"""Results journal: JSONL, one line per finished episode, flushed and fsynced at once.

Line 1 is a header ``{"type": "header", "config": ..., "config_hash": ...}``; every other line is
``{"type": "episode", "key": ..., "tip": ..., "object": ..., "tilt": ..., "index": ..., "seed": ..., "summary": {...}}``
(tilt in degrees, summary metrics as :func:`eval.sim.runner.run_episode` writes them: turns, s, m^2, rad).
A run killed mid-write leaves at most one partial last line, which :func:`read_journal` ignores. Every
complete line is checked (UTF-8 JSON object of the right type and fields, see :func:`check_header` and
:func:`check_episode`): a damaged journal is refused with one line naming the file and the line number,
before ``--resume`` appends to it or ``report`` reads it.
"""

from __future__ import annotations

import json
import math
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import EvalError
from .keys import episode_key

JOURNAL_NAME = "journal.jsonl"

#: Summary fields the reports read, with their JSON types (numbers may be NaN, as the runner writes them).
SUMMARY_FIELDS = {
    "rot_turns": "number",
    "duration": "number",
    "termination": "string",
    "success": "bool",
    "ttft": "number or null",
    "drift": "number",
    "q_mean": "number",
}


def _line(obj) -> bytes:
    return (json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True) + "\n").encode()


def resumable(out_dir, config_hash: str, resume: bool, kind: JournalKind | None = None) -> dict[str, dict]:
    """The finished records (by key) of the journal in ``out_dir`` that a run of configuration ``config_hash``
    may continue (none when there is no journal yet); EvalError when it exists and ``resume`` is off, or it was
    written for another configuration. Reads only. ``kind``: which journal (default :data:`EPISODES`, the
    evaluation's)."""
    kind = kind or EPISODES
    path = Path(out_dir) / kind.name
    check_journal_path(path, kind)
    if not (os.path.lexists(path) and os.path.getsize(path) > 0):
        return {}
    header, episodes = read_journal(path, kind)
    if not resume:
        raise EvalError(
            f"{path} already holds {len(episodes)} {kind.noun}(s); pass ⟦resume⟧ to continue it or choose another ⟦out⟧"
        )
    if header is None or header.get("config_hash") != config_hash:
        raise EvalError(
            f"{path} was written for a different grid configuration; "
            f"resume needs the same options (or choose another ⟦out⟧)"
        )
    return {e["key"]: e for e in episodes}


class Journal:
    """Append-only journal file in ``out_dir`` (opened for each line, so many journals may be in use at once).
    ``kind``: which journal (default :data:`EPISODES`, the evaluation's ``journal.jsonl``)."""

    def __init__(self, out_dir, config: dict, config_hash: str, resume: bool, kind: JournalKind | None = None):
        self.kind = kind or EPISODES
        self.path = Path(out_dir) / self.kind.name
        self.done: dict[str, dict] = resumable(out_dir, config_hash, resume, self.kind)
        if os.path.lexists(self.path) and os.path.getsize(self.path) > 0:
            self._truncate_partial()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "wb") as fh:
                self._write({"type": "header", "config": config, "config_hash": config_hash}, fh)

    def _truncate_partial(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    @staticmethod
    def _write(obj, fh) -> None:
        fh.write(_line(obj))
        fh.flush()
        os.fsync(fh.fileno())

    def append(self, record: dict) -> None:
        """Append one finished record (dict with at least ``key``; an episode for the evaluation's journal) and
        fsync."""
        rec = {"type": self.kind.record_type, **record}
        with open(self.path, "ab") as fh:
            self._write(rec, fh)
        self.done[rec["key"]] = rec

    def close(self) -> None:
        """Nothing to release (every line is written through its own open file); kept for ``with``."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def check_journal_path(path, kind: JournalKind | None = None) -> None:
    """Refuse (EvalError) a journal path that exists but is not a regular file (a folder, a link, a FIFO)."""
    kind = kind or EPISODES
    path = Path(path)
    if os.path.lexists(path):
        mode = os.lstat(path).st_mode
        if not stat.S_ISREG(mode):
            raise EvalError(
                f"{path} is not a regular file; valid: the {kind.name} {kind.writer} writes "
                "(move it away or choose another ⟦out⟧)"
            )


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v) -> bool:
    return _number(v) and math.isfinite(v)


def check_header(rec: dict) -> str | None:
    """What is wrong with a header record (None if it is what :class:`Journal` writes)."""
    cfg = rec.get("config")
    if not isinstance(rec.get("config_hash"), str):
        return "the header has no 'config_hash' string"
    if not isinstance(cfg, dict):
        return "the header has no 'config' object"
    for key in ("fingertips", "objects"):
        items = cfg.get(key)
        if (
            not isinstance(items, list)
            or not items
            or not all(isinstance(x, dict) and isinstance(x.get("name"), str) for x in items)
        ):
            return f"the header's config.{key} is not a list of named entries"
    tilts = cfg.get("tilts")
    if not isinstance(tilts, list) or not tilts or not all(_finite(t) for t in tilts):
        return "the header's config.tilts is not a list of numbers (deg)"
    ep = cfg.get("episode")
    if not isinstance(ep, dict) or not _finite(ep.get("cap_s")) or not ep["cap_s"] > 0:
        return "the header's config.episode.cap_s is not a positive number (s)"
    if not isinstance(cfg.get("policy"), str):
        return "the header's config.policy is not a string"
    if not isinstance(cfg.get("seed"), int) or isinstance(cfg.get("seed"), bool):
        return "the header's config.seed is not an integer"
    return None


def check_episode(rec: dict) -> str | None:
    """What is wrong with an episode record (None if it is what the grid journals)."""
    for key in ("key", "tip", "object"):
        if not isinstance(rec.get(key), str):
            return f"the episode has no '{key}' string"
    if not _finite(rec.get("tilt")):
        return "the episode's 'tilt' is not a number (deg)"
    for key in ("index", "seed"):
        v = rec.get(key)
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            return f"the episode's '{key}' is not a non-negative integer"
    for key in ("candidate", "replicate"):  # absent in journals from before shared candidates
        v = rec.get(key)
        if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 0):
            return f"the episode's '{key}' is not a non-negative integer or null"
    if rec["key"] != episode_key(rec["tip"], rec["object"], rec["tilt"], rec["index"]):
        return f"the episode's key {rec['key']!r} does not match its tip, object, tilt and index"
    s = rec.get("summary")
    if not isinstance(s, dict):
        return "the episode has no 'summary' object"
    for key, kind in SUMMARY_FIELDS.items():
        v = s.get(key)
        ok = {
            "number": _number(v),
            "string": isinstance(v, str),
            "bool": isinstance(v, bool),
            "number or null": v is None or _number(v),
        }[kind]
        if not ok:
            return f"the episode's summary.{key} = {json.dumps(v)[:40]} is not a {kind}"
    if not _finite(s["duration"]) or s["duration"] < 0:
        return f"the episode's summary.duration = {s['duration']} is not a duration (s)"
    mig = s.get("migration")
    if mig is not None and (not isinstance(mig, list) or len(mig) != 4 or not all(_number(x) for x in mig)):
        return "the episode's summary.migration is not four numbers (m)"
    return check_landing(s.get("landing"))


def _numbers(v, n: int | None = None, null: bool = False) -> bool:
    return isinstance(v, list) and (n is None or len(v) == n) and all(_number(x) or (null and x is None) for x in v)


def check_landing(land) -> str | None:
    """What is wrong with an episode's ``summary.landing`` (None: absent, null, or what the runner writes: per
    tip (4) region ``fractions`` and ``contact_time`` (s), ``patch_fraction`` 0..1 or null, ``samples`` rows of
    tip index and x, y, z in mm)."""
    if land is None:
        return None
    if not isinstance(land, dict):
        return "the episode's summary.landing is not an object or null"
    fr = land.get("fractions")
    if not isinstance(fr, list) or len(fr) != 4 or not all(_numbers(row) and row for row in fr):
        return "the episode's summary.landing.fractions is not 4 rows of region fractions"
    if len({len(row) for row in fr}) != 1:
        return "the episode's summary.landing.fractions rows differ in length"
    if not _numbers(land.get("contact_time"), 4):
        return "the episode's summary.landing.contact_time is not four numbers (s)"
    pf = land.get("patch_fraction")
    if pf is not None and not (_finite(pf) and 0 <= pf <= 1):
        return f"the episode's summary.landing.patch_fraction = {json.dumps(pf)[:30]} is not null or 0..1"
    samples = land.get("samples")
    if samples is not None and not (
        isinstance(samples, list) and all(_numbers(r, 4) and r[0] in (0, 1, 2, 3) for r in samples)
    ):
        return "the episode's summary.landing.samples is not rows of (tip index 0..3, x, y, z mm)"
    return None


def check_in_run(rec: dict, header: dict) -> str | None:
    """What is wrong with an episode record for the run its ``header`` describes: a fingertip, object, tilt or
    episode index the run does not have (None when it is one of the run's cells and indices)."""
    cfg = header["config"]
    tips = {x["name"] for x in cfg["fingertips"]}
    tips |= {h.get(k) for h in cfg.get("hands") or () if isinstance(h, dict) for k in ("name", "tip")}
    if rec["tip"] not in tips:
        return f"the record's tip {rec['tip']!r} is not a fingertip of the run"
    if rec["object"] not in {x["name"] for x in cfg["objects"]}:
        return f"the record's object {rec['object']!r} is not an object of the run"
    if float(rec["tilt"]) not in {float(t) for t in cfg["tilts"]}:
        return f"the record's tilt {rec['tilt']!r} is not a tilt of the run (deg)"
    n = cfg.get("episodes")
    reps = cfg.get("replicates", 1)
    if _is_count(n) and _is_count(reps) and rec["index"] >= n * reps:
        return f"the record's index {rec['index']} is outside the run's 0..{n * reps - 1}"
    return None


def _is_count(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def read_journal(path, kind: JournalKind | None = None) -> tuple[dict | None, list[dict]]:
    """(header, records) of a journal file (or of the journal in folder ``path``); later duplicates of a key
    replace earlier ones. Raises EvalError, naming the file and the line, on a damaged journal. ``kind``: which
    journal (default :data:`EPISODES`: the evaluation's, whose records are episodes)."""
    kind = kind or EPISODES
    path = Path(path)
    if os.path.isdir(path):
        path = path / kind.name
    if not os.path.lexists(path):
        raise EvalError(f"no results journal at {path}; valid: the ⟦out⟧ folder of a {kind.writer} run")
    check_journal_path(path, kind)
    header, eps = None, {}
    rtype = kind.record_type
    try:
        with open(path, "rb") as fh:
            for n, raw in enumerate(fh, start=1):
                if not raw.endswith(b"\n"):
                    break  # partial last line of a killed run
                problem, rec = _parse_line(raw)
                if problem is None:
                    if rec.get("type") == "header":
                        problem = "a second header" if n > 1 else kind.check_header(rec)
                        header = rec
                    elif rec.get("type") == rtype:
                        problem = f"{_a(rtype)} before the header" if header is None else kind.check_record(rec)
                        if problem is None and kind.check_in_run is not None:
                            problem = kind.check_in_run(rec, header)
                    else:
                        problem = f"a record of type {json.dumps(rec.get('type'))[:30]}; valid: header, {rtype}"
                if problem is not None:
                    raise EvalError(
                        f"journal {path} line {n} is damaged: {problem}; valid: the journal {kind.writer} "
                        "writes (repair or remove the line, or choose another ⟦out⟧)"
                    )
                if rec["type"] == rtype:
                    eps[rec["key"]] = rec
    except OSError as exc:
        raise EvalError(f"journal {path} cannot be read: {exc.strerror}") from None
    return header, list(eps.values())


def _a(noun: str) -> str:
    return ("an " if noun[:1] in "aeiou" else "a ") + noun


def _parse_line(raw: bytes) -> tuple[str | None, dict | None]:
    if b"\0" in raw:
        return "it holds NUL bytes", None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        return "it is not UTF-8 text", None
    try:
        rec = json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        return "it is not JSON", None
    if not isinstance(rec, dict):
        return f"it holds a JSON {type(rec).__name__}, not an object", None
    return None, rec


@dataclass(frozen=True)
class JournalKind:
    """Which journal a folder holds: its file ``name``, the ``type`` of its records, what a record is called
    (``noun``, in messages), the command that writes it (``writer``) and the checks of its header and of each
    record (a function returning what is wrong, or None). The evaluation's is :data:`EPISODES`; ``tipcast
    perturb`` has its own (:mod:`eval.perturb.journal`), with the same guarantees."""

    name: str
    record_type: str
    noun: str
    writer: str
    check_header: Callable[[dict], str | None]
    check_record: Callable[[dict], str | None]
    check_in_run: Callable[[dict, dict], str | None] | None = None


#: The evaluation's journal: ``journal.jsonl``, one episode per line.
EPISODES = JournalKind(JOURNAL_NAME, "episode", "episode", "tipcast eval", check_header, check_episode, check_in_run)
