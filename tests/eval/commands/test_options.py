"""The options objects of the commands (eval.commands): one per command that runs work, filled from the CLI by one
convention (parameter = field, flag = ``--`` + field with ``-`` for ``_``), frozen, checked in the constructor."""

from __future__ import annotations

import dataclasses

import pytest

import cli
from eval import EvalError
from eval.commands import EvalOptions, PerturbOptions, StudyOptions, SweepOptions, TrainOptions, TuneOptions
from eval.errors import opt

COMMANDS = {
    ("eval",): EvalOptions,
    ("perturb",): PerturbOptions,
    ("sweep",): SweepOptions,
    ("policy", "tune"): TuneOptions,
    ("policy", "train"): TrainOptions,
    ("policy", "study"): StudyOptions,
}


def _command(path):
    import typer

    cmd = typer.main.get_command(cli.app)
    for name in path:
        cmd = cmd.commands[name]
    return cmd


@pytest.mark.parametrize("path", list(COMMANDS), ids=[" ".join(p) for p in COMMANDS])
def test_every_parameter_is_a_field_spelled_by_the_one_convention(path):
    """cli.py fills the options object from its parameters (``Options(**ctx.params)``): every parameter is a field
    of the same name and default, typed as ``cli.flag(name)``, and every field the user sets is a parameter."""
    opts = COMMANDS[path]
    fields = {f.name: f for f in dataclasses.fields(opts) if f.init}
    params = _command(path).params
    assert {p.name for p in params} == set(fields)
    for p in params:
        assert cli.flag(p.name) in p.opts, (p.name, p.opts)
        f = fields[p.name]
        if p.required:
            assert f.default is dataclasses.MISSING, p.name
        else:  # the same default (a repeatable option's None is the field's empty tuple)
            assert p.default == f.default or (p.default is None and f.default == ()), (p.name, p.default, f.default)


def test_options_are_frozen_and_hold_what_they_checked(tmp_path):
    o = EvalOptions(out=str(tmp_path / "run"), fingertips="stock,25:0", objects="cylinder", tilts="0,90", episodes=2)
    assert [t.name for t in o.grid.fingertips] == ["stock", "kx25_ky0"] and o.grid.tilts == (0.0, 90.0)
    assert o.videos.strip_frames == 6  # the video options are checked without --video too
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.seed = 3
    assert not (tmp_path / "run").exists()  # checked, nothing written


def test_errors_name_the_field_and_the_cli_the_flag(tmp_path):
    with pytest.raises(EvalError) as err:
        EvalOptions(out=str(tmp_path / "run"), cache_seed=-1)
    assert str(err.value).startswith("cache_seed = -1; valid: 0..4294967295")  # the library's own words
    assert err.value.args[0].startswith(opt("cache_seed"))
    assert cli._flagged(err.value).startswith("--cache-seed = -1")  # what the user typed
    with pytest.raises(EvalError, match="seeds = -1"):
        StudyOptions(out=str(tmp_path / "study"), seeds="-1", skip_eval=True)


def test_skipped_steps_do_not_skip_checks(tmp_path):
    """A study that skips its evaluation still checks the evaluation's options; a grid sweep its search options."""
    with pytest.raises(EvalError, match="tilt = nan"):
        StudyOptions(out=str(tmp_path / "s"), tilts="nan", skip_eval=True)
    with pytest.raises(EvalError, match="appears twice"):
        StudyOptions(out=str(tmp_path / "s"), fingertips="stock,stock", skip_eval=True)
    with pytest.raises(EvalError, match="trials = 0"):
        SweepOptions(out=str(tmp_path / "w"), kx="0", ky="0", trials=0)
    with pytest.raises(EvalError, match="policy"):
        SweepOptions(out=str(tmp_path / "w"), kx="0", ky="0", policy=str(tmp_path / "missing.npz"))
    with pytest.raises(EvalError, match="bed_mm: bed = 30 x 30 x 30 mm is too small for the base plate"):
        SweepOptions(out=str(tmp_path / "w"), kx="0", ky="0", bed_mm="30")
    ok = SweepOptions(out=str(tmp_path / "w"), kx="0:25:2", ky="0", tilts="0")
    assert ok.spec.points() == [(0.0, 0.0), (25.0, 0.0)] and not (tmp_path / "w").exists()


def test_library_entry_points_take_keywords_only():
    from eval.api import make_grid
    from eval.perturb.options import make_perturb_grid
    from eval.sweep import make_sweep

    for fn, args in ((make_grid, ("stock",)), (make_sweep, ("0", "0")), (make_perturb_grid, ("stock",))):
        with pytest.raises(TypeError):
            fn(*args)
