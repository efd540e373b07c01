"""The contact-level press with the flex skin (eval.sim.flex_probe) against Hertz and the rigid skin."""

import numpy as np
import pytest

import fingertips as ft
from eval import EvalError
from eval.sim import flex_probe
from hand_models.flex_skin import FlexSkinSpec
from tests.conftest import run_cli

#: A coarser mesh than the default (1 mm near the contact, 3 layers) so the test runs in seconds.
COARSE = flex_probe.PressSettings(skin=FlexSkinSpec(fine=0.001, fine_half=0.003, growth=1.6, layers=3))


@pytest.fixture(scope="module")
def ball_on_sphere():
    tip = ft.preset("sphere")
    return (
        flex_probe.analytic(tip, "sphere", 0.025, COARSE),
        flex_probe.press(tip, "sphere", 0.025, "flex", COARSE),
        flex_probe.press(tip, "sphere", 0.025, "rigid", COARSE),
    )


def test_flex_is_stable_and_balances_the_load(ball_on_sphere):
    _, flex, _ = ball_on_sphere
    assert flex["vertices"] > 300 and flex["nv"] > 600  # full per-vertex dofs, not a reduced basis
    for row in flex["loads"]:
        assert row["finite"]
        assert abs(row["balance_error"]) < 0.02  # net contact force on the object = load within 2 %
        assert row["object_speed"] < 1e-3  # settled (m/s)
    approach = [r["approach"] for r in flex["loads"]]
    assert np.all(np.diff(approach) > 0)  # presses deeper with load


def test_flex_patch_is_larger_than_rigid_and_near_hertz(ball_on_sphere):
    ana, flex, rigid = ball_on_sphere
    for a, f, r in zip(ana, flex["loads"], rigid["loads"], strict=True):
        fp, rp = f["patch"], r["patch"]
        assert fp["n"] > rp["n"] and fp["area"] > rp["area"] and fp["a_x"] > rp["a_x"]
        if a["load_n"] == 1.0:  # within a factor 1.6 of Hertz (coarse mesh: the fine default is closer)
            assert 1 / 1.6 < fp["a_x"] / a["a_x"] < 1.6 and 1 / 1.6 < fp["a_y"] / a["a_y"] < 1.6
            assert 1 / 1.6**2 < fp["area"] / a["area"] < 1.6**2
    # the flex is orders of magnitude softer than the rigid skin's soft contact, and within 3x of Hertz
    k_flex, k_rigid, k_h = flex["loads"][1]["stiffness"], rigid["loads"][1]["stiffness"], ana[1]["stiffness_hertz"]
    assert k_flex < k_rigid / 3 and 1 / 3 < k_flex / k_h < 3


def test_markdown_marks_unresolved_lengths():
    tip = ft.preset("aligned")
    res = [
        {
            "fingertip": "aligned",
            "object": "cylinder",
            "analytic": flex_probe.analytic(tip, "cylinder", 0.028, COARSE),
            "flex": {
                "spacing_min": 0.001,
                "loads": [{"patch": {"n": 5, "area": 1e-5, "a_x": 5e-4, "a_y": 0.01, "line_length": 0.02}}] * 3,
            },
            "rigid": {"loads": [{"patch": {"n": 1, "area": 0.0, "a_x": 0.0, "a_y": 0.0}, "stiffness": 5e4}] * 3},
        }
    ]
    for row in res[0]["flex"]["loads"]:
        row.setdefault("balance_error", 0.0)
    text = flex_probe.markdown(res)
    # the line contact's cross semi-axis (0.84 mm at 0.5 N) is under two 1 mm spacings: not a number
    assert text.count("unres.") == 3 and "1 pt" in text


def test_bad_skin_is_one_line(capsys):
    code, _, err = run_cli(["analyze", "--preset", "aligned", "--sim", "--skin", "gel"], capsys)
    assert code == 2 and err.strip() == "tipcast: error: --skin = 'gel'; valid: rigid, flex"
    code, _, err = run_cli(["analyze", "--preset", "aligned", "--skin", "flex"], capsys)
    assert code == 2 and "--skin flex needs --sim" in err and len(err.strip().splitlines()) == 1
    code, out, err = run_cli(["analyze", "--preset", "flat", "--sim", "--skin", "flex", "--modulus-mpa", "500"], capsys)
    assert code == 2 and "young = 5e+08 Pa" in err and len(err.strip().splitlines()) == 1 and out == ""
    with pytest.raises(EvalError, match="not cast"):
        flex_probe.press_scene(ft.preset("stock"), ft.analysis.ObjectSurface.named("sphere", 0.025), "flex")


def test_same_inputs_same_numbers():
    tiny = flex_probe.PressSettings(
        loads=(0.5, 1.0), hold_s=0.05, skin=FlexSkinSpec(fine=0.002, fine_half=0.0, growth=2.0, layers=2)
    )
    tip = ft.preset("orth")
    a = flex_probe.press(tip, "cylinder", 0.028, "flex", tiny)
    b = flex_probe.press(tip, "cylinder", 0.028, "flex", tiny)
    a.pop("seconds"), b.pop("seconds")
    assert a == b
