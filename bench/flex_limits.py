"""What MuJoCo's flex cannot do for the silicone skin, each as a minimal model (seconds to run).

A Dragon Skin 30 block (E = 0.593 MPa, 10 x 10 x 4 mm, 6 x 6 x 3 vertices, full per-vertex dofs, pinned at the
bottom) pressed by a 20 g ball (r 25 mm) with 0.5 N. Printed per case: compiles or the error; the ball's
penetration into the skin's surface and the skin's largest vertex displacement.

1. physical vertex masses (the block's 0.43 g spread over its vertices): MuJoCo's contact stiffness (solref) is
   an acceleration per metre scaled by the contact's effective mass, here the vertex's (~10 mg): the ball sinks
   millimetres into an undeformed skin (the skin carries the load by penetration, not by elasticity);
2. the same with every vertex at 10 g (tipcast's quasi-static mass scaling): the skin deforms, the ball
   penetrates micrometres;
3. integrator implicitfast / implicit: refused with flex elasticity (MuJoCo 4);
4. joint damping on the vertex bodies (to settle the quasi-static press faster): refused;
5. solver PGS with integrator discrete: refused.

    python bench/flex_limits.py
"""

from __future__ import annotations

import mujoco
import numpy as np

BLOCK = """
<mujoco>
  <option timestep="0.001" gravity="0 0 0" integrator="{integrator}" solver="{solver}"/>
  <worldbody>
    <body name="pad">
      <flexcomp name="skin" type="grid" count="6 6 3" spacing="0.002 0.002 0.002" pos="0 0 -0.002" dim="3"
                dof="full" radius="0.0002" mass="{mass}">
        <elasticity young="5.93e5" poisson="0.4" damping="0.002"/>
        <contact condim="3" solref="0.002 1" solimp="0.95 0.99 0.0001" selfcollide="none"/>
        <pin gridrange="0 0 0 5 5 0"/>
      </flexcomp>
    </body>
    <body name="ball" pos="0 0 0.0252">
      <joint name="z" type="slide" axis="0 0 1" damping="0.2"/>
      <geom type="sphere" size="0.025" mass="0.02" solref="0.002 1" solimp="0.95 0.99 0.0001"/>
    </body>
  </worldbody>
</mujoco>"""


def case(title: str, mass: float, integrator="discrete", solver="CG", vertex_damping=False) -> None:
    xml = BLOCK.format(mass=mass, integrator=integrator, solver=solver)
    try:
        spec = mujoco.MjSpec.from_string(xml)
        if vertex_damping:
            for j in spec.joints:
                if j.name != "z":
                    j.damping = [0.01, 0.0, 0.0]
        m = spec.compile()
    except ValueError as exc:
        print(f"- {title}: refused: {str(exc).splitlines()[0]}")
        return
    d = mujoco.MjData(m)
    ball = m.body("ball").id
    x0 = None
    for _ in range(500):
        d.xfrc_applied[ball, 2] = -0.5
        mujoco.mj_step(m, d)
        if x0 is None:
            x0 = d.flexvert_xpos.copy()
    pen = -min((d.contact.dist[k] for k in range(d.ncon)), default=0.0)
    disp = float(np.abs(d.flexvert_xpos - x0).max())
    print(
        f"- {title}: penetration {pen * 1e3:.3f} mm, largest skin displacement {disp * 1e3:.3f} mm, {d.ncon} contacts"
    )


def main() -> None:
    print(f"mujoco {mujoco.__version__}")
    case("1 physical vertex masses (block 0.43 g)", 0.00043)
    case("2 vertices at 10 g each (quasi-static mass scaling)", 0.01 * 108)
    case("3a integrator implicitfast", 1.08, integrator="implicitfast")
    case("3b integrator implicit", 1.08, integrator="implicit")
    case("4 joint damping on the vertex bodies", 1.08, vertex_damping=True)
    case("5 solver PGS with integrator discrete", 1.08, solver="PGS")


if __name__ == "__main__":
    main()
