"""eval.errors: option places in messages (opt / render) and the one check of a seed."""

import pytest

from eval.errors import SEED_MAX, EvalError, check_number, check_seed, opt, render


def test_option_places_render_as_field_names_or_as_the_callers_spelling():
    text = f"{opt('cache_seed')} = -1; valid with {opt('executor')} ray"
    assert opt(opt("x")) == opt("x")  # helpers may take a name or a place
    assert render(text) == "cache_seed = -1; valid with executor ray"
    assert render(text, lambda n: "--" + n.replace("_", "-")) == "--cache-seed = -1; valid with --executor ray"
    assert str(EvalError(text)) == render(text) and EvalError(text).args[0] == text


@pytest.mark.parametrize("bad", [-1, SEED_MAX + 1, 1.5, "3", True, None])
def test_a_seed_is_a_32_bit_integer(bad):
    assert check_seed(0) == 0 and check_seed(SEED_MAX) == SEED_MAX
    with pytest.raises(EvalError, match=r"^seeds = .*valid: 0\.\.4294967295"):
        check_seed(bad, "seeds")


def test_numbers_are_finite_and_in_range():
    assert check_number(0.5, "x", 0.0, 1.0) == 0.5
    for bad in (float("nan"), float("inf"), -0.1, 1.1, True, "1"):
        with pytest.raises(EvalError, match="x = "):
            check_number(bad, "x", 0.0, 1.0)
    with pytest.raises(EvalError, match="> 0"):
        check_number(0.0, "x", low_open=True)
