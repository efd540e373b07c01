"""``tipcast demo OUT``: the whole pipeline on the embedded defaults.

Stages, each writing one sub-folder of OUT: fingertips/ -> molds/ -> hands/ -> eval/ (+ report).
Every stage function takes (out_dir, quick, progress) and returns summary lines.
"""
from __future__ import annotations

from pathlib import Path


def _fingertips(out: Path, quick: bool, progress) -> list[str]:
    import fingertips as ft
    from fingertips import analysis
    from fingertips.design import write_designs
    from fingertips.outputs import atomic_write_bytes
    from fingertips.preview import render_png

    specs = ft.all_presets()
    task = progress.add_task("fingertips", total=len(specs)) if progress else None
    write_designs(specs, out / "fingertips", on_done=(lambda _n: progress.advance(task)) if progress else None)
    atomic_write_bytes(out / "fingertips" / "analysis.md", analysis.markdown(specs).encode())
    render_png([ft.build(s) for s in specs], out / "fingertips" / "preview.png")
    return [f"fingertips: {len(specs)} designs, analysis.md, preview.png -> {out / 'fingertips'}"]


# Stage list; later stages append here (molds, hands, eval).
STAGES = [_fingertips]


def run_demo(out: str | Path, quick: bool = False, progress=None) -> list[str]:
    """Run every stage into ``out``; returns the summary lines to print."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    for stage in STAGES:
        lines += stage(out, quick, progress)
    return lines
