"""The scripted rolling probe (`tipcast analyze --sim`): MuJoCo against the contact-geometry prior."""

import json
import math

import pytest

import fingertips as ft
from eval.sim.probe import ProbeSettings, probe
from tests.conftest import run_cli

#: The mobility table's Y_c row per (fingertip, object): zero off-axis curvature on a can pivots, the rest roll.
MOBILITY_Y = {("flat", "cylinder"): "zero", ("aligned", "cylinder"): "zero"}


@pytest.mark.parametrize("obj,radius", [("cylinder", 0.028), ("sphere", 0.025)])
@pytest.mark.parametrize("tip", ["flat", "sphere", "aligned", "orth"])
def test_contact_travel_follows_montana_and_the_mobility_table(tip, obj, radius):
    """The README's claim, at its own tolerance: every cast preset on both objects within 1 % of s_f."""
    r = probe(ft.preset(tip), obj, radius)
    x = r["x"]
    kf = ft.preset(tip).kx
    assert x["analytic_travel"] == pytest.approx(x["theta_reached_rad"] / (1 / radius + kf))
    assert x["within_tolerance"] and abs(x["relative_error"]) < 0.01, x["relative_error"]
    assert r["y"]["measured_mobility"] == MOBILITY_Y.get((tip, obj), "nonzero") and r["y"]["agrees"]


def test_larger_roll_moves_the_contact_further():
    small = probe(ft.preset("aligned"), "cylinder", 0.028, ProbeSettings(theta=math.radians(10)))
    large = probe(ft.preset("aligned"), "cylinder", 0.028, ProbeSettings(theta=math.radians(20)))
    assert large["x"]["simulated_mean"] == pytest.approx(2 * small["x"]["simulated_mean"], rel=0.1)


def test_cli_sim_json_and_bad_angle(capsys):
    code, out, _ = run_cli(["analyze", "--preset", "orth", "--sim", "--json"], capsys)
    assert code == 0
    got = json.loads(out)
    rows = got["rolling"]
    assert [(r["fingertip"], r["object"]) for r in rows] == [("orth", "cylinder"), ("orth", "sphere")]
    ramps = got["ramps"]  # the perturbation ramps on the same probe (contact level)
    assert {r["direction"] for r in ramps} >= {"+X", "+Y", "-Y", "+RX"} and all(r["fingertip"] == "orth" for r in ramps)
    code, _, err = run_cli(["analyze", "--preset", "orth", "--sim", "--theta-deg", "0"], capsys)
    assert code == 2 and "--theta-deg = 0" in err and len(err.strip().splitlines()) == 1
