"""Bill of materials (SI: m^3, kg) and the bench notes ``fabrication.md`` of a mold set."""

from __future__ import annotations

import math

from .assembly import MoldSet
from .params import BOLT_LENGTHS

#: Heat-set insert thread by hole diameter (m): the usual brass inserts for printed parts.
_INSERT_THREADS = ((0.0026, "M1.6"), (0.0036, "M2"), (0.0040, "M2.5"), (0.0048, "M3"), (0.0060, "M4"))

PRINT_FACE = {
    "base": "its flat bottom (pins up)",
    "core": "its mount face (insert holes down)",
    "cavity_a": "its palmar outer face (x max; cavity opening up, nut traps on the bed)",
    "cavity_b": "its dorsal outer face (x min; cavity opening and pins up)",
}


def insert_thread(hole_diameter: float) -> str:
    """Thread size of the heat-set insert that fits a hole of ``hole_diameter`` (m)."""
    for d, name in _INSERT_THREADS:
        if hole_diameter <= d:
            return name
    return "M5"


def bolt_length(ms: MoldSet) -> float:
    """Shortest standard bolt (m) that spans both halves and a full nut in its trap."""
    p, L = ms.params, ms.layout
    span = L.block_hi[0] - L.block_lo[0]
    trap = p.bolt.nut_thickness + p.clearance + 0.0002
    need = span - trap + p.bolt.nut_thickness
    for length in BOLT_LENGTHS:
        if length >= need - 1e-9:
            return length
    return math.ceil(need * 200) / 200


def bill_of_materials(ms: MoldSet) -> dict:
    """Materials for one casting (kg, m^3): silicone Part A / Part B (1:1 by mass) with the waste
    margin, PLA per printed part (100 % infill, an upper bound), inserts, bolts and nuts."""
    p, spec = ms.params, ms.spec
    void = ms.checks["void"]["volume"] if ms.checks else ms.cavity_shape.volume() - ms.core_blank.volume()
    silicone_volume = void + ms.channel_volume
    silicone = silicone_volume * spec.skin_density * (1.0 + p.waste)
    pla = {name: float(part.volume()) * p.pla_density for name, part in ms.parts.items()}
    n_bolts = 2 * len(ms.layout.bolt_z)
    return {
        "silicone": {
            "material": "Smooth-On Dragon Skin 30",
            "cast_volume": void,
            "sprue_and_vents_volume": ms.channel_volume,
            "density": spec.skin_density,
            "waste": p.waste,
            "total_mass": silicone,
            "part_a_mass": silicone / 2,
            "part_b_mass": silicone / 2,
        },
        "pla": {"density": p.pla_density, "mass": pla, "total_mass": sum(pla.values())},
        "inserts": {
            "count": spec.core.inserts.count,
            "thread": insert_thread(spec.core.inserts.hole_diameter),
            "hole_diameter": spec.core.inserts.hole_diameter,
            "hole_depth": spec.core.inserts.hole_depth,
        },
        "bolts": {"count": n_bolts, "size": p.bolt.name, "length": bolt_length(ms), "nuts": n_bolts},
    }


def _g(kg: float) -> str:
    return f"{kg * 1e3:.1f} g"


def fabrication_md(ms: MoldSet, bom: dict) -> str:
    """The bench notes: parts to print, bill of materials and the casting steps (markdown)."""
    spec, p = ms.spec, ms.params
    sil, pla, ins, bolts = bom["silicone"], bom["pla"], bom["inserts"], bom["bolts"]
    checks = ms.checks
    lines = [
        f"# Casting mold: fingertip `{spec.name}` (kx = {spec.kx:g} 1/m, ky = {spec.ky:g} 1/m)",
        "",
        "Four PLA parts, STL in mm in the assembly position (Allegro tip frame, casting orientation:",
        "mount face down, +z up). `base.stl` and `core.stl` are shared by every design with this envelope;",
        "only `cavity_a.stl` (palmar half, pulled +x) and `cavity_b.stl` (dorsal half, pulled -x) change.",
        "",
        "## Parts to print (PLA)",
        "",
        "| part | PLA at 100 % infill | lay it on | size as printed (mm) | thinnest wall |",
        "|---|---|---|---|---|",
    ]
    for name in ("base", "core", "cavity_a", "cavity_b"):
        rec = checks["parts"][name] if checks else None
        size = " x ".join(f"{v * 1e3:.1f}" for v in (*rec["bed"]["footprint"], rec["bed"]["height"])) if rec else "-"
        wall = (
            (
                f"{rec['min_wall'] * 1e3:.2f} mm"
                if rec["min_wall"] < 2 * p.min_wall - 1e-12
                else f">= {2 * p.min_wall * 1e3:.1f} mm"
            )
            if rec
            else "-"
        )
        lines.append(f"| `{name}.stl` | {_g(pla['mass'][name])} | {PRINT_FACE[name]} | {size} | {wall} |")
    lines += [
        "",
        f"Print bed checked: {' x '.join(f'{v * 1e3:g}' for v in p.bed)} mm. Pin/socket clearance "
        f"{p.clearance * 1e3:g} mm; minimum wall {p.min_wall * 1e3:g} mm; cavity wall {p.wall * 1e3:g} mm; "
        f"shrinkage compensation {p.shrinkage * 100:g} %.",
        "",
        "## Bill of materials",
        "",
        f"- Silicone, {sil['material']}: {_g(sil['total_mass'])} in total = **Part A {_g(sil['part_a_mass'])} + "
        f"Part B {_g(sil['part_b_mass'])}** (1:1 by mass); cast {sil['cast_volume'] * 1e9 / 1e3:.2f} cm^3 + sprue "
        f"and vents {sil['sprue_and_vents_volume'] * 1e9 / 1e3:.2f} cm^3, density {sil['density']:g} kg/m^3, "
        f"waste margin {sil['waste'] * 100:g} %.",
        f"- PLA: {_g(pla['total_mass'])} for the four parts (less with partial infill).",
        f"- {ins['count']} x brass heat-set threaded insert, {ins['thread']}, "
        f"for a Ø{ins['hole_diameter'] * 1e3:g} mm x "
        f"{ins['hole_depth'] * 1e3:g} mm hole (pressed into the core after curing).",
        f"- {bolts['count']} x {bolts['size']} x {bolts['length'] * 1e3:g} mm bolt + {bolts['nuts']} x {bolts['size']} "
        f"hex nut (clamp the halves; nuts sit in the traps on `cavity_a`).",
        "- Mould release agent (e.g. Ease Release 200), fine sandpaper (400 grit), mixing cup and stick,",
        "  vacuum chamber, scale (0.1 g).",
        "",
        "## Casting steps",
        "",
        "1. Print the four parts. Lightly sand the parting surfaces (the plane faces where the halves meet and",
        "   where they sit on the base) so they close without a gap.",
        "2. Coat every surface that touches silicone with release agent (cavity, core outside, base top,",
        "   sprue and vents); let it dry.",
        "3. Stand the core on the base plate, its insert holes over the base pins; set both cavity halves on the",
        "   base (pins into sockets), close them on the registration pins and clamp them with the bolts and nuts.",
        f"4. Weigh Part A ({_g(sil['part_a_mass'])}) and Part B ({_g(sil['part_b_mass'])}) and hand-mix them "
        "at 1:1 by mass, scraping sides and bottom.",
        "5. Vacuum-degas the mix for about 5 minutes.",
        "6. Pour slowly into the funnel at the top in one thin stream, until silicone rises in every vent.",
        "7. Cure closed at room temperature for about 16 hours.",
        "8. Demold: remove the bolts, pull `cavity_a` along +x and `cavity_b` along -x, lift the cast tip with its",
        "   core off the base pins; trim the sprue and vent stubs.",
        f"9. Press the {ins['count']} heat-set inserts ({ins['thread']}) into the core's holes with a soldering iron;",
        "   the exposed threads mount the tip on the Allegro's distal link.",
        "",
        "## Checks passed",
        "",
    ]
    if checks:
        v, d, a = checks["void"], checks["demold"], checks.get("air", {})
        lines += [
            "- every part watertight, manifold, one body; walls >= "
            f"{p.min_wall * 1e3:g} mm (ray test from every triangle)",
            f"- parts do not overlap (largest intersection {max(checks['overlaps'].values()) * 1e9:.2e} mm^3); "
            f"silicone void {v['volume'] * 1e9:.1f} mm^3 vs skin {v['expected_skin_volume'] * 1e9:.1f} mm^3 "
            f"({v['relative_error'] * 100:+.3f} %)",
            f"- parting plane x = {d['parting_x'] * 1e3:.2f} mm (undercut-free range "
            f"{d['undercut_free_range'][0] * 1e3:.2f} to {d['undercut_free_range'][1] * 1e3:.2f} mm); parting line "
            f"{d['contact_patch_clearance'] * 1e3:.1f} mm dorsal of the contact patch",
        ]
        if a:
            lines.append(
                f"- pour test: {a['void_voxels']} voxels of {a['pitch'] * 1e3:g} mm, "
                f"{a['trapped_voxels']} trapped; {len(ms.channels)} openings (1 sprue, "
                f"{len(ms.channels) - 1} vents)"
            )
    return "\n".join(lines) + "\n"
