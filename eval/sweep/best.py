"""``OUT/best/``: the chosen design, ready to print and load.

- ``fingertip/``: the design (outer, skin, core as STL and OBJ in mm; design.json), as ``tipcast fingertip``;
- ``molds/``: its full mold set (base, core, two cavity halves as STL in mm, exploded.png, fabrication.md with
  the bill of materials and the casting steps, mold.json), as ``tipcast mold`` with the sweep's mold parameters;
- ``hand/``: the hand variant the sweep evaluated (embedded Allegro base: hand.xml, hand.urdf, meshes/,
  manifest.json), as ``tipcast hand``;
- ``best.json``: the point, its result row, the verdict and the sweep's configuration hash.

Written whole (atomically, kind "sweep best"); replaced only when tipcast wrote it, and left as it is when it
already holds the same choice from the same sweep.
"""

from __future__ import annotations

import json
from pathlib import Path

from fingertips.common import atomic_dir, json_bytes

from .options import SweepSpec
from .store import BEST_DIR, BEST_KIND


def write_best(spec: SweepSpec, out: Path, row: dict, verdict: dict) -> tuple[Path, bool]:
    """Write ``out/best/`` for result row ``row``; returns (its path, whether it was (re)written)."""
    import fingertips as ft
    import molds
    from fingertips.common import check_replaceable
    from fingertips.design import write_design
    from hand_models.variant import write_variant

    from ..sim.hands import pair_spec

    target = Path(out) / BEST_DIR
    public = {k: v for k, v in row.items() if k != "objective_values"}
    doc = {
        "point": {"name": row["name"], "kx": row["kx"], "ky": row["ky"]},
        "result": public,
        "verdict": verdict,
        "objective": spec.objective.describe(),
        "sweep_config_hash": spec.config_hash(),
    }
    current = target / "best.json"
    try:
        if current.is_file() and json.loads(current.read_text()) == json.loads(json_bytes(doc)):
            check_replaceable(target, BEST_KIND, "⟦out⟧")
            return target, False
    except (OSError, ValueError):
        pass
    spec_tip = pair_spec(row["kx"], row["ky"])
    solid = ft.build(spec_tip)
    ms = molds.make_mold(spec_tip, spec.molds)
    with atomic_dir(target, kind=BEST_KIND, what="⟦out⟧") as tmp:
        write_design(solid, tmp / "fingertip")
        molds.write_mold(ms, tmp / "molds")
        write_variant(spec_tip, tmp / "hand", base="builtin")
        (tmp / "best.json").write_bytes(json_bytes(doc))
    return target, True
