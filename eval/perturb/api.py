"""One-call entry points of ``tipcast perturb`` (the CLI and the demo call these): build the run from plain options
(:func:`eval.perturb.options.make_perturb_grid`), run it, write the report, and the contact-level ramps of
``tipcast analyze --sim``. Every option and path is checked before anything is written (EvalError / PathError)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..errors import EvalError
from .driver import check_perturb, run_perturb
from .journal import read_perturb
from .options import make_perturb_grid
from .report import REPORT_KIND, load_summary, write_report
from .spec import PerturbGrid


def check_run(
    pgrid: PerturbGrid,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    address: str | None = None,
) -> Path:
    """Everything :func:`perturb` writes, checked first: the run (:func:`eval.perturb.driver.check_perturb`) and
    ``OUT/report/`` (absent, empty or a perturbation report tipcast wrote)."""
    from fingertips.common import check_replaceable

    out = check_perturb(pgrid, out, workers, executor, resume, address)
    check_replaceable(out / "report", REPORT_KIND, "⟦out⟧")
    return out


def perturb(
    pgrid: PerturbGrid,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    on_record: Callable[[dict], None] | None = None,
    on_cache: Callable[[str], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    plots: bool = True,
    contact: bool = True,
    pool=None,
    address: str | None = None,
) -> tuple[list[str], list[Path]]:
    """Run ``pgrid`` into ``out`` (``perturb.jsonl``, ``contact.json`` with the contact-level ramps of its
    fingertips when ``contact``, ``report/``). Returns (summary lines, report files)."""
    out = check_run(pgrid, out, resume, workers, executor, address if pool is None else None)
    run = run_perturb(
        pgrid,
        out,
        resume=resume,
        workers=workers,
        executor=executor,
        on_record=on_record,
        on_cache=on_cache,
        on_start=on_start,
        pool=pool,
        address=address,
    )
    lines = list(run.cache_lines)
    lines.append(
        f"perturb: {run.n_run} test records run, {run.n_skipped} already in the journal -> {out / 'perturb.jsonl'}"
    )
    if contact and "ramp" in pgrid.tests.tests:
        write_contact(pgrid, out)
    files = write_report(out, with_plots=plots)
    lines += headline(out)
    lines.append(f"report: {out / 'report'} ({len(files)} files)")
    return lines, files


def write_contact(pgrid: PerturbGrid, out: Path) -> Path:
    """The contact-level ramps (:mod:`.contact`) of the run's fingertips on its cylinders, to ``out/contact.json``
    (the report puts them beside the hand's)."""
    from fingertips.common import atomic_write_bytes, json_bytes

    from .contact import ContactSpec, contact_ramps

    radii = [float(o.lateral_radius) for o in pgrid.grid.objects if o.shape == "cylinder"]
    results = contact_ramps(pgrid.grid.fingertips, [("cylinder", radii[0])], ContactSpec()) if radii else []
    path = out / "contact.json"
    atomic_write_bytes(path, json_bytes(results))
    return path


def headline(out) -> list[str]:
    """The report's verdict line(s) on the paper's hypothesis."""
    md = (Path(out) / "report" / "report.md").read_text(encoding="utf-8")
    return [line for line in md.splitlines() if line.startswith("**Verdict")]


def report(out, plots: bool = True) -> tuple[list[str], list[Path]]:
    """``tipcast report OUT`` for a perturbation run: check ``out`` and ``out/report`` and rewrite the report."""
    from fingertips.common import check_out_dir, check_replaceable

    out = check_out_dir(out, "OUT")
    read_perturb(out)
    check_replaceable(out / "report", REPORT_KIND, "OUT")
    files = write_report(out, with_plots=plots)
    return headline(out), files


def is_perturb_run(out) -> bool:
    """Whether folder ``out`` holds a perturbation journal (and no evaluation journal)."""
    p = Path(out)
    try:
        return (p / "perturb.jsonl").is_file() and not (p / "journal.jsonl").exists()
    except (OSError, ValueError):  # a path the system refuses (too long, NUL): the eval report says why
        return False


def contact_analysis(specs, radius: float = 0.028, load: float = 1.0, on_done=None) -> list[dict]:
    """``tipcast analyze --sim``'s contact-level ramps: every fingertip on the can (cylinder of ``radius`` m) pressed
    at ``load`` N, the default ramp directions."""
    from .contact import ContactSpec, contact_ramps

    if not (0.005 <= radius <= 0.2):
        raise EvalError(f"⟦radius_mm⟧ = {radius * 1e3:g}; valid: 5 to 200 mm")
    return contact_ramps(specs, (("cylinder", radius),), ContactSpec(load=load), on_done=on_done)


__all__ = ["check_run", "contact_analysis", "is_perturb_run", "load_summary", "make_perturb_grid", "perturb", "report"]
