"""Draw tipcast's rooms and the imports between them -> docs/images/layers.png.

The rooms and their order come from tests/layers.py (the data tests/test_layers.py checks); the imports are
parsed from the sources as that test parses them. Left: the rooms bottom-up, one arc per pair of rooms that
import each other (from the importer to the imported room, width by the number of import statements); right:
the same counts as a matrix (rows import columns). Usage: ``python3 docs/layers.py [OUT.png]``.
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.layers import LAYERS, all_edges, room_of  # noqa: E402

#: What each room holds (picture labels only).
HOLDS = {
    "fingertips.common": "files, hashes, paths",
    "fingertips": "stage 1: fingertip geometry",
    "molds": "stage 2: casting molds",
    "hand_models": "stage 3: Allegro variants",
    "eval.errors": "EvalError",
    "eval.exec": "executor: processes, Ray",
    "eval.sim": "physics core, episode loop",
    "eval.policies": "policies, gait tuner",
    "eval.experiment": "grids, journal, stats",
    "eval.render": "frames, overlay, video",
    "eval.report": "tables, plots, strips",
    "eval.api": "library facade",
    "eval.perturb": "disturbance rejection",
    "eval.sweep": "(kx, ky) sweep",
    "eval.rl": "RL training",
    "eval.demo": "tipcast demo",
    "eval.commands": "one options object per command",
    "cli": "tipcast command line",
}


def room_counts() -> Counter:
    """(importer room, imported room) -> import statements, own room left out."""
    counts: Counter = Counter()
    for e in all_edges():
        a, b = room_of(e.importer), room_of(e.target)
        if a != b:
            counts[(a, b)] += 1
    return counts


def draw(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    counts = room_counts()
    rooms = [r for layer in LAYERS for r in layer]
    row = {r: i for i, r in enumerate(rooms)}
    cmap = plt.get_cmap("tab20")
    colour = {r: cmap(i % 20) for i, r in enumerate(rooms)}
    fig, (ax, mx) = plt.subplots(1, 2, figsize=(14, 8.8), gridspec_kw={"width_ratios": [0.8, 1.0]})

    # left: the rooms bottom-up and the arcs between them
    w, h = 3.4, 0.74
    for r in rooms:
        y = row[r]
        ax.add_patch(
            FancyBboxPatch(
                (0, y - h / 2),
                w,
                h,
                boxstyle="round,pad=0.02,rounding_size=0.12",
                fc=(*colour[r][:3], 0.28),
                ec=colour[r],
                lw=1.4,
            )
        )
        ax.text(0.12, y + 0.1, r, fontsize=10.5, fontweight="bold", va="center")
        ax.text(0.12, y - 0.2, HOLDS.get(r, ""), fontsize=8.5, va="center", color="0.25")
    for layer in LAYERS:
        if len(layer) > 1:
            lo, hi = min(row[r] for r in layer), max(row[r] for r in layer)
            ax.plot([-0.18, -0.18], [lo - 0.4, hi + 0.4], color="0.3", lw=1.2)
            ax.text(-0.3, (lo + hi) / 2, "one layer:\nsiblings", fontsize=8, ha="right", va="center", color="0.3")
    for (a, b), n in sorted(counts.items(), key=lambda kv: row[kv[0][0]] - row[kv[0][1]], reverse=True):
        span = row[a] - row[b]
        arrow = FancyArrowPatch(
            (w, row[a]),
            (w, row[b]),
            connectionstyle=f"arc3,rad={-0.55 if span > 0 else 0.55}",
            arrowstyle="-|>",
            mutation_scale=9,
            lw=0.6 + 0.55 * math.log2(n),
            color=colour[a],
            alpha=0.75,
            shrinkA=2,
            shrinkB=2,
        )
        ax.add_patch(arrow)
    ax.set_xlim(-1.45, w + 2.3)
    ax.set_ylim(-0.8, len(rooms) - 0.2)
    ax.axis("off")
    ax.set_title(
        "Rooms, bottom-up, and who imports whom (arc: importer -> imported,\nwidth ~ log2 of the "
        "import statements; colour of the importer)",
        fontsize=11,
    )

    # right: the matrix of import statements (rows import columns)
    order = rooms[::-1]
    n = len(order)
    for i, a in enumerate(order):
        for j, b in enumerate(order):
            if a == b:
                mx.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fc="0.85", ec="none"))
            elif any(a in layer and b in layer for layer in LAYERS):
                mx.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fc="none", ec="0.55", hatch="///", lw=0))
            elif row[b] > row[a]:
                mx.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fc="0.96", ec="none"))
            k = counts.get((a, b), 0)
            if k:
                mx.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fc=(*colour[a][:3], 0.55), ec="white"))
                mx.text(j, i, str(k), ha="center", va="center", fontsize=8.5)
    mx.set_xticks(range(n), order, rotation=60, ha="right", fontsize=9)
    mx.set_yticks(range(n), order, fontsize=9)
    mx.set_xlim(-0.5, n - 0.5)
    mx.set_ylim(n - 0.5, -0.5)
    mx.set_aspect("equal")
    mx.tick_params(length=0)
    for s in mx.spines.values():
        s.set_visible(False)
    mx.set_title(
        "Import statements, row imports column: every count right of the diagonal\n(pale: upward, "
        "forbidden; hatched: between siblings, forbidden; grey: own room)",
        fontsize=11,
    )
    fig.suptitle(
        "tipcast's layers: a module imports its own room and lower layers only; siblings never "
        "import each other; no cycles (tests/test_layers.py)",
        fontsize=12.5,
        y=0.995,
    )
    fig.tight_layout(rect=(0, 0.01, 1, 0.985))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight", pad_inches=0.15, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "docs" / "images" / "layers.png"
    draw(target)
    print(target)
