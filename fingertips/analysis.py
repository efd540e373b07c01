"""Local contact-geometry prior (paper Sec. 2.3 and appendix "Details of the Local Contact-Geometry Prior").

Everything is in the contact frame F_c = {X_c, Y_c, Z_c}: X_c = task rolling direction,
Y_c = off-axis direction, Z_c = inward object normal. Curvature matrices K_o (object), K_f
(fingertip) and K = K_o + K_f are diagonal 2x2 matrices in 1/m (principal axes aligned with
X_c, Y_c). Under pure rolling (Montana) the fingertip contact point moves as
u_f' = K^-1 [-w_y, w_x], and a task-aligned rolling angle theta moves it by s_f = theta / K_xx.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import FingertipError
from .spec import FingertipSpec

_TOL = 1e-9  # 1/m: curvature treated as zero below this


@dataclass(frozen=True)
class ObjectSurface:
    """An object's surface at the contact, by principal curvatures along X_c and Y_c (1/m)."""

    name: str
    kx: float
    ky: float
    radius: float | None = None  # m, for cylinder/sphere

    @staticmethod
    def named(kind: str, radius: float = 0.028) -> ObjectSurface:
        """``cylinder`` (radius m, axis along Y_c, so curved along X_c), ``sphere`` (radius m) or
        ``cuboid`` (a flat face)."""
        if kind not in ("cylinder", "sphere", "cuboid"):
            raise FingertipError(f"object = {kind!r} is not known; valid: cylinder, sphere, cuboid")
        if kind == "cuboid":
            return ObjectSurface("cuboid", 0.0, 0.0, None)
        if not (math.isfinite(radius) and 0.001 <= radius <= 1.0):
            raise FingertipError(f"radius = {radius * 1e3:g} mm is out of range; valid: 1 to 1000 mm")
        if kind == "cylinder":
            return ObjectSurface("cylinder", 1.0 / radius, 0.0, radius)
        return ObjectSurface("sphere", 1.0 / radius, 1.0 / radius, radius)


def mobility(k_object: float, k_finger: float) -> str:
    """Rolling mobility along one tangent axis, in the words of the paper's mobility table:
    ``zero`` (no relative curvature), ``moderate`` (object curvature only), ``high`` (object
    and fingertip add up), ``nonzero`` (fingertip curvature only), ``low`` (a concave fingertip
    reduces the object's curvature) or ``conformal`` (relative curvature <= 0 but not zero: the
    fingertip is more concave than the object is convex, no single contact point)."""
    k = k_object + k_finger
    if abs(k) <= _TOL:
        return "zero"
    if k < 0:
        return "conformal"
    if abs(k_finger) <= _TOL:
        return "moderate"
    if abs(k_object) <= _TOL:
        return "nonzero" if k_finger > 0 else "conformal"
    return "high" if k_finger > 0 else "low"


@dataclass(frozen=True)
class HertzPatch:
    """Hertz contact patch for a normal load (N) on a rigid object: semi-axes along X_c and Y_c (m).

    ``kind`` is ``point`` (elliptical patch), ``line`` (one relative curvature zero: the patch
    spans the fingertip along that axis; the other semi-axis from 2-D Hertz with the load spread
    over that length) or ``flat`` (no Hertz solution: both relative curvatures zero)."""

    kind: str
    a_x: float | None
    a_y: float | None
    pressure_max: float | None  # Pa

    def to_dict(self) -> dict:
        return {"kind": self.kind, "a_x": self.a_x, "a_y": self.a_y, "pressure_max": self.pressure_max}


def _ellip_ke(m: float) -> tuple[float, float]:
    """Complete elliptic integrals K(m), E(m) of parameter m = e^2 by the AGM."""
    a, b, c2 = 1.0, math.sqrt(1.0 - m), m
    total, power = 0.5 * c2, 0.5
    for _ in range(40):
        a, b, c = 0.5 * (a + b), math.sqrt(a * b), 0.5 * (a - b)
        power *= 2.0
        total += power * c * c
        if abs(c) < 1e-16:
            break
    K = math.pi / (2.0 * a)
    return K, K * (1.0 - total)


def hertz(
    kx_rel: float, ky_rel: float, load: float, modulus: float, poisson: float, span_x: float, span_y: float
) -> HertzPatch:
    """Hertz patch semi-axes (m) for relative curvatures (1/m) along X_c / Y_c, normal ``load`` (N),
    silicone Young's ``modulus`` (Pa) and Poisson ratio against a rigid body. ``span_x``/``span_y``
    (m) are the fingertip's extents along X_c / Y_c, used for line contacts.
    Elliptical case solved exactly (Johnson, Contact Mechanics, Sec. 4.2): with A <= B half the
    relative curvatures, the eccentricity e solves B/A = ((a/b)^2 E(e) - K(e)) / (K(e) - E(e)) and
    a^3 = 3 P (K - E) / (2 pi E* e^2 A), b = a sqrt(1 - e^2), p0 = 3 P / (2 pi a b)."""
    e_star = modulus / (1.0 - poisson**2)
    pos_x, pos_y = kx_rel > _TOL, ky_rel > _TOL
    if pos_x and pos_y:
        A, B = 0.5 * min(kx_rel, ky_rel), 0.5 * max(kx_rel, ky_rel)
        ratio = B / A
        if ratio - 1.0 < 1e-9:
            a = b = (3.0 * load / (8.0 * e_star * A)) ** (1.0 / 3.0)
        else:
            lo, hi = 1e-12, 1.0 - 1e-15
            for _ in range(200):
                m = 0.5 * (lo + hi)
                K, E = _ellip_ke(m)
                if (E / (1.0 - m) - K) / (K - E) < ratio:
                    lo = m
                else:
                    hi = m
            m = 0.5 * (lo + hi)
            K, E = _ellip_ke(m)
            a = (3.0 * load * (K - E) / (2.0 * math.pi * e_star * m * A)) ** (1.0 / 3.0)
            b = a * math.sqrt(1.0 - m)
        p0 = 1.5 * load / (math.pi * a * b)
        # a lies along the less curved direction
        ax, ay = (a, b) if kx_rel <= ky_rel else (b, a)
        return HertzPatch("point", ax, ay, p0)
    if pos_x or pos_y:
        k_rel = kx_rel if pos_x else ky_rel
        length = span_y if pos_x else span_x
        b = math.sqrt(4.0 * (load / length) / (math.pi * e_star * k_rel))
        p0 = 2.0 * (load / length) / (math.pi * b)
        return HertzPatch("line", b if pos_x else length / 2, length / 2 if pos_x else b, p0)
    return HertzPatch("flat", None, None, None)


@dataclass(frozen=True)
class ContactAnalysis:
    """The contact-geometry prior of one fingertip on one object (contact frame, 1/m, m, rad)."""

    fingertip: str
    object: ObjectSurface
    K_o: np.ndarray
    K_f: np.ndarray
    K: np.ndarray
    mobility_x: str
    mobility_y: str
    arc_per_turn: float | None  # s_f for theta = 2 pi (m); None when K_xx <= 0
    usable_x: float  # usable contact-surface length along X_c on the fingertip (m)
    turn_fraction: float | None  # arc_per_turn / usable_x: how much of the surface one turn uses
    theta_usable: float | None  # rolling angle (rad) that fits in the usable surface
    hertz: HertzPatch | None

    def to_dict(self) -> dict:
        return {
            "fingertip": self.fingertip,
            "object": self.object.name,
            "object_radius": self.object.radius,
            "K_o": self.K_o.tolist(),
            "K_f": self.K_f.tolist(),
            "K": self.K.tolist(),
            "mobility_x": self.mobility_x,
            "mobility_y": self.mobility_y,
            "arc_per_turn": self.arc_per_turn,
            "usable_x": self.usable_x,
            "turn_fraction": self.turn_fraction,
            "theta_usable": self.theta_usable,
            "hertz": None if self.hertz is None else self.hertz.to_dict(),
        }


def usable_extents(spec: FingertipSpec) -> tuple[float, float]:
    """Usable contact-surface length (m) along X_c and Y_c: the palmar face minus its fillets
    (stock: a quarter of the hemisphere's circumference)."""
    if spec.kind == "stock":
        q = 0.5 * math.pi * spec.stock_radius
        return q, q
    R = spec.mapping.tip_R_contact()
    sizes = np.array([spec.depth, spec.width - 2 * spec.edge_fillet, spec.length - spec.tip_fillet])
    return float(np.abs(R[:, 0]) @ sizes), float(np.abs(R[:, 1]) @ sizes)


def analyze(
    spec: FingertipSpec, obj: ObjectSurface, load: float | None = None, modulus: float = 0.593e6, poisson: float = 0.49
) -> ContactAnalysis:
    """Analyse ``spec`` against ``obj``. ``load`` (N) enables the Hertz patch; ``modulus`` (Pa)
    defaults to Dragon Skin 30's 100 % modulus (86 psi), ``poisson`` to 0.49."""
    if load is not None and not (math.isfinite(load) and 0.0 < load <= 100.0):
        raise FingertipError(f"load = {load:g} N is out of range; valid: above 0 up to 100 N")
    if not (math.isfinite(modulus) and 1e4 <= modulus <= 1e10):
        raise FingertipError(f"modulus = {modulus / 1e6:g} MPa is out of range; valid: 0.01 to 10000 MPa")
    if not (math.isfinite(poisson) and 0.0 <= poisson < 0.5):
        raise FingertipError(f"poisson = {poisson:g} is out of range; valid: 0 to 0.5 (exclusive)")
    K_o = np.diag([obj.kx, obj.ky])
    K_f = spec.curvature_matrix()
    K = K_o + K_f
    usable_x, usable_y = usable_extents(spec)
    kxx = float(K[0, 0])
    arc = 2.0 * math.pi / kxx if kxx > _TOL else None
    patch = None
    if load is not None:
        patch = hertz(kxx, float(K[1, 1]), load, modulus, poisson, usable_x, usable_y)
    return ContactAnalysis(
        fingertip=spec.name,
        object=obj,
        K_o=K_o,
        K_f=K_f,
        K=K,
        mobility_x=mobility(obj.kx, spec.kx),
        mobility_y=mobility(obj.ky, spec.ky),
        arc_per_turn=arc,
        usable_x=usable_x,
        turn_fraction=None if arc is None else arc / usable_x,
        theta_usable=usable_x * kxx if kxx > _TOL else None,
        hertz=patch,
    )


def analyze_many(specs, obj: ObjectSurface, **kw) -> list[ContactAnalysis]:
    """:func:`analyze` for each spec."""
    return [analyze(s, obj, **kw) for s in specs]


def table(results: list[ContactAnalysis]):
    """A rich Table of analyses (mm and 1/m for display)."""
    from rich.table import Table

    obj = results[0].object if results else None
    title = "Contact-geometry prior" + (
        f" on {obj.name}" + (f" r = {obj.radius * 1e3:g} mm" if obj and obj.radius else "") if obj else ""
    )
    title += " (patch frame: X_c = +z_tip along the finger, Y_c = -y_tip, Z_c = +x_tip; see fingertips/frames.py)"
    t = Table(title=title)
    for col in ("tip", "K_f 1/m", "K 1/m", "X_c mob.", "Y_c mob.", "s_f/turn mm", "turn/usable", "Hertz mm"):
        t.add_column(col, no_wrap=True)
    for r in results:
        hz = "-"
        if r.hertz is not None:
            hz = (
                r.hertz.kind
                if r.hertz.a_x is None
                else f"{r.hertz.a_x * 1e3:.2f}x{r.hertz.a_y * 1e3:.2f} {r.hertz.kind}"
            )
        t.add_row(
            r.fingertip,
            f"{r.K_f[0, 0]:.1f}, {r.K_f[1, 1]:.1f}",
            f"{r.K[0, 0]:.1f}, {r.K[1, 1]:.1f}",
            r.mobility_x,
            r.mobility_y,
            "-" if r.arc_per_turn is None else f"{r.arc_per_turn * 1e3:.1f}",
            "-" if r.turn_fraction is None else f"{r.turn_fraction:.2f}",
            hz,
        )
    return t


def markdown(specs, load: float = 1.0) -> str:
    """Markdown report of every spec against the paper's three objects (cylinder r 28 mm with its
    axis along Y_c, ball r 25 mm, cuboid face), with Hertz patches at ``load`` N."""
    objs = [ObjectSurface.named("cylinder", 0.028), ObjectSurface.named("sphere", 0.025), ObjectSurface.named("cuboid")]
    lines = [
        "# Contact-geometry prior",
        "",
        "Contact frame (the designed patch's own tangent frame): X_c = task rolling direction (default +z of the "
        "tip frame, along the finger), Y_c = off-axis (-y_tip), Z_c = inward object normal (+x_tip). "
        f"Curvatures in 1/m, lengths in mm, Hertz patch at {load:g} N on Dragon Skin 30 (E = 0.593 MPa).",
        "",
    ]
    for o in objs:
        lines += [
            f"## {o.name}" + (f" (r = {o.radius * 1e3:g} mm)" if o.radius else " (flat face)"),
            "",
            "| fingertip | K_f | K = K_o + K_f | X_c mobility | Y_c mobility | s_f per turn (mm) | turn / usable "
            "| Hertz a_x x a_y (mm) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for s in specs:
            r = analyze(s, o, load=load)
            hz = (
                r.hertz.kind
                if r.hertz.a_x is None
                else f"{r.hertz.a_x * 1e3:.2f} x {r.hertz.a_y * 1e3:.2f} ({r.hertz.kind})"
            )
            lines.append(
                f"| {s.name} | diag({s.kx:.1f}, {s.ky:.1f}) | diag({r.K[0, 0]:.1f}, {r.K[1, 1]:.1f}) | "
                f"{r.mobility_x} | {r.mobility_y} | "
                f"{'-' if r.arc_per_turn is None else f'{r.arc_per_turn * 1e3:.1f}'} | "
                f"{'-' if r.turn_fraction is None else f'{r.turn_fraction:.2f}'} | {hz} |"
            )
        lines.append("")
    return "\n".join(lines)
