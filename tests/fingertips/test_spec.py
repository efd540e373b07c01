"""Spec validation: every bad value is refused with one line naming parameter, value and range."""

import math

import pytest

import fingertips as ft


@pytest.mark.parametrize(
    "kwargs,words",
    [
        (dict(kx=90.0), ["kx = 90", "valid", "1/m"]),
        (dict(ky=-90.0), ["ky = -90", "valid"]),
        (dict(kx=math.nan), ["kx", "nan"]),
        (dict(ky=math.inf), ["ky", "inf"]),
        (dict(width=-0.01), ["width = -10 mm", "valid"]),
        (dict(depth=0.0), ["depth", "valid"]),
        (dict(length=-0.001), ["length", "valid"]),
        (dict(skin_min=0.0), ["skin_min", "valid"]),
        (dict(skin_density=-5.0), ["skin_density", "valid"]),
        (dict(kind="glass"), ["kind", "valid"]),
    ],
)
def test_invalid_specs_raise_one_line(kwargs, words):
    with pytest.raises(ft.FingertipError) as err:
        ft.FingertipSpec(**kwargs)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_too_thin_skin_is_refused_at_build():
    with pytest.raises(ft.FingertipError, match="skin over the core"):
        ft.build(ft.custom(0.0, 70.0))


def test_unknown_preset():
    with pytest.raises(ft.FingertipError, match="preset = 'round'"):
        ft.preset("round")


def test_spec_round_trips_through_dict():
    s = ft.custom(12.5, -3.0, name="mine")
    assert ft.FingertipSpec.from_dict(s.to_dict()) == s


def test_presets_share_everything_but_curvature():
    specs = [ft.preset(n) for n in ft.CAST_PRESETS]
    strip = [{k: v for k, v in s.to_dict().items() if k not in ("name", "kx", "ky")} for s in specs]
    assert all(d == strip[0] for d in strip)
    assert {(s.kx, s.ky) for s in specs} == {(0, 0), (25, 25), (25, 0), (0, 25)}
