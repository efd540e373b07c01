"""Names of one perturbation test: its journal key (one place, read by the grid that writes the journal and by the
journal that checks it)."""

from __future__ import annotations


def start_key(tip: str, obj: str, tilt: float, index: int) -> str:
    """Key of one start, e.g. ``aligned|cylinder|90|3`` (tilt in degrees, grasp index in the cell)."""
    return f"{tip}|{obj}|{float(tilt):g}|{index}"


def record_key(start, test: str, direction: str, magnitude: float | None) -> str:
    """Journal key of one test of ``start`` (anything with ``tip``, ``obj``, ``tilt``, ``index``), e.g.
    ``aligned|cylinder|90|3|ramp|+Y|-`` or ``aligned|cylinder|90|3|impulse|-Z|0.2``."""
    mag = "-" if magnitude is None else f"{float(magnitude):g}"
    return f"{start_key(start.tip, start.obj, start.tilt, start.index)}|{test}|{direction}|{mag}"
