"""The one fingertip grammar (eval.sim.hands.parse_fingertip): preset | KX:KY | design folder | hand folder."""

import pytest

import fingertips as ft
from eval import EvalError
from eval.sim.hands import fingertip_spec, parse_fingertip


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    from fingertips.design import write_designs
    from hand_models.variant import write_variant

    d = tmp_path_factory.mktemp("grammar")
    write_designs([ft.custom(30.0, 5.0, name="mine")], d / "designs")
    hand = write_variant(ft.preset("stock"), d / "hands" / "stock")
    return d / "designs" / "mine", hand


def test_every_form_of_the_grammar(folders):
    design, hand = folders
    assert parse_fingertip("aligned") == (ft.preset("aligned"), None)
    spec, ref = parse_fingertip(" 30 : 5 ")
    assert ref is None and (spec.name, spec.kx, spec.ky) == ("kx30_ky5", 30.0, 5.0)
    spec, ref = parse_fingertip(str(design))
    assert ref is None and (spec.name, spec.kx, spec.ky) == ("mine", 30.0, 5.0)
    assert parse_fingertip(str(design / "design.json"))[0] == spec
    spec, ref = parse_fingertip(str(hand))
    assert ref is not None and spec.name == ref.tip == "stock-builtin" and ref.folder == str(hand.resolve())


def test_a_hand_folder_in_fingertips_is_the_same_as_hand(folders, tmp_path):
    from eval.api import make_grid

    _design, hand = folders
    kw = dict(objects="cylinder", tilts="0", episodes=1, cache_dir=str(tmp_path))
    a = make_grid(fingertips=f"aligned,{hand}", **kw)
    b = make_grid(fingertips="aligned", hands=[str(hand)], **kw)
    assert a.config_hash() == b.config_hash() and [t.name for t in a.fingertips] == ["aligned", "stock-builtin"]
    with pytest.raises(EvalError, match="appears twice"):
        make_grid(fingertips=str(hand), hands=[str(hand)], **kw)
    with pytest.raises(EvalError, match="hand = .*not a tipcast hand variant|hand = .*valid"):
        make_grid(fingertips="aligned", hands=[str(_design)], **kw)


def test_where_a_hand_cannot_be_used_as_written_it_is_refused(folders):
    _design, hand = folders
    with pytest.raises(EvalError, match="fingertip: .* hand variant folder"):
        fingertip_spec(str(hand), "fingertip")
    for bad, words in (("nosuch", "not known"), ("30:x", "not a curvature pair"), ("nan:0", "not a finite")):
        with pytest.raises(EvalError, match=words):
            parse_fingertip(bad)
