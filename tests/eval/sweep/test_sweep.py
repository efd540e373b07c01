"""tipcast sweep (issue 13) with real MuJoCo, manifold3d and CoACD at small settings: options, fingertip items and
hand folders for tipcast eval, shared caches, a 2 x 1 grid sweep end to end (one point infeasible), resume, a
small Optuna search with successive halving and its recovery, and the Ray executor on the same sweep."""

from __future__ import annotations

import json
import math
import shutil
import socket

import numpy as np
import pytest

import fingertips as ft
from eval import EvalError
from eval.experiment.journal import read_journal
from eval.sim.hands import fingertip_spec, pair_name
from eval.sweep import make_sweep, parse_objective, parse_range
from tests.conftest import run_cli

TINY = ["--objects", "cylinder", "--tilts", "0", "--episodes", "1", "--cap-s", "1", "--cache-candidates", "3"]


# ---------------------------------------------------------------- options
def test_ranges_objectives_and_names():
    assert parse_range("-10:50:5", "kx").values() == [-10.0, 5.0, 20.0, 35.0, 50.0]
    assert parse_range("25", "ky").values() == [25.0]
    assert parse_range("-10:40", "kx", search=True).lo == -10.0
    for bad, needle in (
        ("", "empty"),
        ("10:0:3", "reversed"),
        ("0:10:0", "N = 0"),
        ("nan:1:2", "not finite"),
        ("0:90:3", "|kx| < 83.3"),
        ("0:1:x", "whole number"),
        ("5:5:3", "empty range"),
        ("0:1:1", "N = 1"),
        ("a:b:2", "not a number"),
        ("1:2:3:4", "MIN:MAX:N"),
    ):
        with pytest.raises(EvalError, match="kx"):
            parse_range(bad, "kx")
        with pytest.raises(EvalError, match=needle.replace("|", r"\|")):
            parse_range(bad, "kx")
    with pytest.raises(EvalError, match="N is for grid sweeps"):
        parse_range("0:10:3", "kx", search=True)
    with pytest.raises(EvalError, match=r"\|ky\| < 74.3"):
        parse_range("-80:0:2", "ky")
    o = parse_objective("sr + 0.1*rot - 2*drift")
    assert o.terms == ((1.0, "sr"), (0.1, "rot"), (-2.0, "drift")) and "score = sr + 0.1*rot - 2*drift" in o.describe()
    s = {"success": True, "rot_turns": 2.0, "drift": 0.05, "duration": 35.0}
    assert o.episode_value(s, 35.0) == pytest.approx(1 + 0.2 - 0.1)
    assert parse_objective("SR").describe().startswith("SR")
    for bad in ("foo", "sr+", "sr*2", "sr sr", "0*sr", "sr+sr", ""):
        with pytest.raises(EvalError, match="objective"):
            parse_objective(bad)
    assert pair_name(30, 5) == "kx30_ky5" and pair_name(-10, 25.5) == "kx-10_ky25.5" and pair_name(-0.0, 0) == "kx0_ky0"


def test_fingertip_items(tmp_path):
    assert fingertip_spec("30:5") == ft.custom(30.0, 5.0, name="kx30_ky5")
    assert fingertip_spec(" -10 : 25 ").name == "kx-10_ky25"
    assert fingertip_spec("aligned") == ft.preset("aligned")
    from fingertips.design import write_designs

    write_designs([ft.custom(12.0, -4.0, name="mine")], tmp_path / "tips")
    assert fingertip_spec(str(tmp_path / "tips" / "mine")) == ft.custom(12.0, -4.0, name="mine")
    assert fingertip_spec(str(tmp_path / "tips" / "mine" / "design.json")).name == "mine"
    for bad, needle in (
        ("90:5", "too curved"),
        ("nan:5", "not a finite"),
        ("1:2:3", "not a curvature pair"),
        ("foo", "not known"),
        (str(tmp_path), "not a fingertip design"),
    ):
        with pytest.raises(EvalError, match=needle):
            fingertip_spec(bad)
    (tmp_path / "bad.json").write_text(json.dumps({"schema": "tipcast.fingertip/1", "spec": {"kx": "x"}}))
    with pytest.raises(EvalError, match="invalid fingertip spec"):
        fingertip_spec(str(tmp_path / "bad.json"))


def test_preset_and_its_numeric_twin_share_the_grasp_cache(tmp_path):
    from eval.sim.grasp_cache import grasp_set
    from eval.sim.hands import hand_spec
    from eval.sim.objects import PRESET_OBJECTS

    assert hand_spec("aligned").to_xml() == hand_spec("25:0").to_xml()  # the name is not in the model
    cyl = PRESET_OBJECTS["cylinder"]
    a = grasp_set("aligned", cyl, (0,), n_candidates=2, cache_dir=tmp_path)
    b = grasp_set("25:0", cyl, (0,), n_candidates=2, cache_dir=tmp_path)
    assert not a.from_disk and b.from_disk and a.key == b.key and len(list(tmp_path.iterdir())) == 1
    assert b.label == "kx25_ky0/cylinder" and a.stable == b.stable


# ---------------------------------------------------------------- --hand
def test_hand_folder_is_evaluated_as_written(tmp_path):
    from eval.api import make_grid
    from eval.experiment.driver import run_grid
    from eval.experiment.spec import grid_from_config
    from eval.sim.variants import hand_ref
    from hand_models.variant import write_variant

    folder = write_variant(ft.preset("aligned"), tmp_path / "hands" / "aligned")
    grid = make_grid(
        fingertips="aligned",
        objects="cylinder",
        tilts="0",
        episodes=1,
        policy="hold",
        cap_s=0.5,
        cache_candidates=2,
        cache_dir=str(tmp_path / "grasps"),
        hands=[str(folder)],
    )
    assert [s.name for s in grid.fingertips] == ["aligned", "aligned-builtin"]
    cfg = grid.config()
    assert cfg["hands"][0]["tip"] == "aligned-builtin" and len(cfg["hands"][0]["digest"]) == 64
    assert grid_from_config(cfg).config_hash() == grid.config_hash()
    only = make_grid(fingertips=None, objects="cylinder", tilts="0", episodes=1, hands=[str(folder)])
    assert [s.name for s in only.fingertips] == ["aligned-builtin"]  # --hand alone: no default presets
    run = run_grid(grid, tmp_path / "run", workers=1)
    assert run.n_run == 2
    eps = {e["tip"]: e["summary"] for e in read_journal(tmp_path / "run")[1]}
    assert set(eps) == {"aligned", "aligned-builtin"}
    # the folder's model is the embedded hand with the same tip (its own mesh names and files)
    from eval.sim.hands import hand_spec

    ref, _spec = hand_ref(folder)
    a, b = hand_spec("aligned").compile(), ref.mjspec().compile()
    assert (a.nq, a.ngeom, a.nmesh) == (b.nq, b.ngeom, b.nmesh)
    assert a.body_mass.sum() == pytest.approx(b.body_mass.sum(), rel=1e-6)  # MJCF text keeps 6 digits
    # a changed file is refused up front, and by a worker when it changes after the grid was made
    (folder / "hand.xml").write_text((folder / "hand.xml").read_text().replace("tipcast_aligned", "tipcast_x", 1))
    with pytest.raises(EvalError, match="changed since tipcast wrote it"):
        hand_ref(folder)
    from eval.sim.variants import _load

    with pytest.raises(EvalError, match="changed since the evaluation was configured"):
        _load.__wrapped__(str(folder), cfg["hands"][0]["digest"])
    for bad, needle in ((tmp_path / "nothing", "does not exist"), (tmp_path, "no .tipcast marker")):
        with pytest.raises(EvalError, match=needle):
            hand_ref(bad)


@pytest.mark.parametrize(
    "base",
    ["simlab_allegro_hand_description/allegro_hand_description_right.urdf", "menagerie_wonik_allegro/right_hand.xml"],
)
def test_hand_folder_of_an_upstream_base_runs_under_the_evaluation_physics(tmp_path, shared_allegro, base):
    """A variant built on an upstream model keeps its base's geometry, but the evaluation pins the joint dynamics
    and the link contacts: the SimLab URDF's friction loss (5-12 N m) would otherwise lock the 0.5 N m motors."""
    import mujoco

    from eval.api import make_grid
    from eval.experiment.driver import run_grid
    from eval.sim.objects import PRESET_OBJECTS
    from eval.sim.scene import PhysicsSpec, Scene
    from eval.sim.variants import hand_ref
    from hand_models.variant import write_variant

    folder = write_variant(ft.preset("aligned"), tmp_path / "hand", base=str(shared_allegro / base))
    raw = mujoco.MjModel.from_xml_path(str(folder / "hand.xml"))
    ref, _ = hand_ref(folder)
    sc = Scene.create("aligned", PRESET_OBJECTS["cylinder"], 0.0, hand=ref)
    m, ph = sc.model, PhysicsSpec()
    if "simlab" in base:
        assert raw.dof_frictionloss.max() > 1.0  # what the file says
    assert np.all(m.dof_frictionloss[sc.dofadr] == ph.frictionloss) and np.all(m.dof_armature[sc.dofadr] == ph.armature)
    assert np.all(m.dof_damping[sc.dofadr] == ph.damping)
    assert np.all(m.actuator_gainprm[sc.act_ids, 0] == ph.kp) and np.all(
        m.actuator_forcerange[sc.act_ids, 1] == ph.force_limit
    )
    links = [g for g in range(m.ngeom) if m.geom_priority[g] == 10]
    assert links and np.allclose(m.geom_solref[links], ph.solref)
    # and it is evaluated end to end (its own grasp cache, one short episode of the built-in gait)
    grid = make_grid(
        fingertips=None,
        objects="cylinder",
        tilts="0",
        episodes=1,
        cap_s=1.0,
        cache_candidates=2,
        cache_dir=str(tmp_path / "grasps"),
        hands=[str(folder)],
    )
    run = run_grid(grid, tmp_path / "run", workers=1)
    assert run.n_run == 1 and read_journal(tmp_path / "run")[1][0]["tip"].startswith("aligned-")


# ---------------------------------------------------------------- grid sweep, end to end
@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    """A 2 x 1 grid: (0, 50) is castable, (50, 50) leaves too little skin over the core (infeasible)."""
    root = tmp_path_factory.mktemp("sweep")
    args = [
        "sweep",
        "--kx",
        "0:50:2",
        "--ky",
        "50",
        *TINY,
        "--cache-dir",
        str(root / "grasps"),
        "--workers",
        "2",
        "--out",
        str(root / "out"),
    ]
    code = run_cli(args)[0]
    assert code == 0
    return root, args


@pytest.mark.slow
def test_grid_sweep_writes_report_best_and_keeps_the_infeasible_point(grid_sweep):
    root, _args = grid_sweep
    out = root / "out"
    header = json.loads((out / "sweep.json").read_text())
    assert header["config"]["mode"] == "grid" and header["config"]["kx"] == {"lo": 0.0, "hi": 50.0, "n": 2}
    assert sorted(p.name for p in (out / "points").iterdir()) == ["kx0_ky50"]
    assert len(read_journal(out / "points" / "kx0_ky50")[1]) == 1
    rows = json.loads((out / "report" / "points.json").read_text())["points"]
    by = {r["name"]: r for r in rows}
    assert set(by) == {"kx0_ky50", "kx50_ky50"}
    assert by["kx50_ky50"]["feasible"] is False and by["kx50_ky50"]["stage"] == "fingertip"
    assert "skin" in by["kx50_ky50"]["reason"]
    ok = by["kx0_ky50"]
    assert ok["feasible"] and ok["n"] == 1 and ok["mold"]["min_wall"] >= 0.0012 and ok["hulls"] == 1
    for k in ("sr", "rot", "ttt", "drift", "quality", "objective"):
        assert math.isfinite(ok[k]) and len(ok[f"{k}_ci"]) == 2
    csv_lines = (out / "report" / "points.csv").read_text().splitlines()
    assert len(csv_lines) == 3 and "kx50_ky50" in csv_lines[2] and "skin" in csv_lines[2]
    md = (out / "report" / "summary.md").read_text()
    assert "Objective (maximised): SR" in md and "Infeasible points" in md and "only fully evaluated" in md
    assert (out / "report" / "summary.tex").read_text().count(r"\toprule") == 1
    for png in ("heatmaps.png", "priors.png"):
        assert (out / "report" / png).stat().st_size > 10000
    best = out / "best"
    assert json.loads((best / "best.json").read_text())["point"]["name"] == "kx0_ky50"
    for f in (
        "fingertip/design.json",
        "fingertip/outer.stl",
        "molds/fabrication.md",
        "molds/cavity_a.stl",
        "molds/base.stl",
        "hand/hand.xml",
        "hand/hand.urdf",
        "hand/manifest.json",
    ):
        assert (best / f).is_file(), f
    from eval.sim.variants import hand_ref

    ref, spec = hand_ref(best / "hand")  # the best hand is a tipcast variant folder tipcast eval --hand accepts
    assert spec.kx == 0.0 and spec.ky == 50.0 and ref.tip == "kx0_ky50-builtin"


def test_grid_sweep_resume_runs_nothing_and_refuses_another_sweep(grid_sweep, capsys, tmp_path):
    root, args = grid_sweep
    out = tmp_path / "out"  # a copy: the shared fixture's sweep stays as the other tests read it
    shutil.copytree(root / "out", out)
    args = [a if a != str(root / "out") else str(out) for a in args]
    mtime = (out / "best" / "best.json").stat().st_mtime_ns
    code, stdout, err = run_cli(args + ["--resume", "--objective", "rot", "--no-plots"], capsys)  # re-ranked only
    assert code == 0, err
    assert "0 episodes run, 1 already in the journals" in stdout
    assert "Rot (mean turns" in (out / "report" / "summary.md").read_text()
    assert (out / "best" / "best.json").stat().st_mtime_ns != mtime  # new objective: best.json rewritten
    # a point journal that lost its episode (killed before the line was written): resume runs just that one
    journal = out / "points" / "kx0_ky50" / "journal.jsonl"
    lines = journal.read_bytes().splitlines(keepends=True)
    journal.write_bytes(lines[0] + lines[1][:40])  # header + a partial line
    code, stdout, err = run_cli(args + ["--resume", "--objective", "rot", "--no-plots"], capsys)
    assert code == 0, err
    assert "1 episodes run, 0 already in the journals" in stdout and len(read_journal(journal)[1]) == 1
    code, _o, err = run_cli([a if a != "0:50:2" else "0:50:3" for a in args] + ["--resume"], capsys)
    assert code == 2 and "another sweep (its kx.n differs)" in err and len(err.strip().splitlines()) == 1
    code, _o, err = run_cli(args, capsys)
    assert code == 2 and "already holds a sweep; pass --resume" in err


@pytest.mark.slow
def test_ray_sweep_gives_the_process_sweeps_episodes(grid_sweep, tmp_path):
    root, args = grid_sweep
    out = tmp_path / "ray"
    code = run_cli([a if a != str(root / "out") else str(out) for a in args] + ["--executor", "ray"])[0]
    assert code == 0
    a = {e["key"]: e["summary"] for e in read_journal(root / "out" / "points" / "kx0_ky50")[1]}
    b = {e["key"]: e["summary"] for e in read_journal(out / "points" / "kx0_ky50")[1]}
    assert a == b and len(a) == 1


# ---------------------------------------------------------------- search
@pytest.mark.slow
def test_search_with_successive_halving_and_resume(tmp_path, capsys):
    from optuna.trial import TrialState

    from eval.sweep import search

    out = tmp_path / "s"
    args = [
        "sweep",
        "--search",
        "--kx",
        "0:30",
        "--ky",
        "0:30",
        "--objects",
        "cylinder",
        "--tilts",
        "0",
        "--episodes",
        "2",
        "--min-episodes",
        "1",
        "--cap-s",
        "1",
        "--cache-candidates",
        "3",
        "--trials",
        "2",
        "--batch",
        "2",
        "--workers",
        "1",
        "--cache-dir",
        str(tmp_path / "grasps"),
        "--objective",
        "rot",
        "--no-plots",
        "--out",
        str(out),
    ]
    code, stdout, err = run_cli(args, capsys)
    assert code == 0, err
    assert (out / "study.journal").is_file()
    spec = make_sweep(
        kx="0:30",
        ky="0:30",
        objects="cylinder",
        tilts="0",
        episodes=2,
        cap_s=1.0,
        cache_candidates=3,
        cache_dir=str(tmp_path / "grasps"),
        objective="rot",
        search=True,
        trials=2,
        batch=2,
    )
    study = search.open_study(spec, out)
    trials = study.get_trials()
    assert len(trials) == 2 and all(t.state in (TrialState.COMPLETE, TrialState.PRUNED) for t in trials)
    for t in trials:
        assert set(t.intermediate_values) <= {1, 2} and 1 in t.intermediate_values
        eps = read_journal(out / "points" / t.user_attrs["name"])[1]
        assert len(eps) == (2 if t.state == TrialState.COMPLETE else 1)  # pruned points keep the episodes they got
    # resume with one more trial: the two finished ones are not run again
    more = list(args)
    more[more.index("--trials") + 1] = "3"
    code, stdout, err = run_cli(more + ["--resume"], capsys)
    assert code == 0, err
    assert len(search.open_study(spec, out).get_trials()) == 3
    rows = json.loads((out / "report" / "points.json").read_text())["points"]
    assert sum(len(r["trials"]) for r in rows) == 3
    assert (out / "best" / "molds" / "fabrication.md").is_file()


def test_interrupted_trials_are_asked_again(tmp_path):
    from optuna.trial import TrialState

    from eval.sweep import search

    spec = make_sweep(kx="0:30", ky="0:30", search=True, trials=3, sampler="cmaes")
    study = search.open_study(spec, tmp_path)
    t = study.ask(search.distributions(spec))
    t.set_user_attr("owner", {"host": socket.gethostname(), "pid": 2**22 + 12345})  # a process that is gone
    mine = study.ask(search.distributions(spec))
    mine.set_user_attr("owner", search.owner())  # this process: still running, left alone
    assert search.recover(study) == 1
    states = {x.number: x.state for x in study.get_trials()}
    assert states[t.number] == TrialState.FAIL and states[mine.number] == TrialState.RUNNING
    again = study.ask(search.distributions(spec))  # the enqueued point comes first
    assert again.params == t.params
    assert search.counts(study) == (0, 2)
    assert search.point_of({"kx": 12.345, "ky": 29.99}, spec) == (12.3, 30.0)


def test_prior_maps_agree_with_the_analysis():
    import numpy as np

    from eval.sweep.plots import MOBILITY, prior_maps
    from fingertips.analysis import ObjectSurface, analyze

    gx, gy = np.array([-10.0, 0.0, 25.0]), np.array([-20.0, 0.0, 30.0])
    for surf in (
        ObjectSurface.named("cylinder", 0.028),
        ObjectSurface.named("sphere", 0.025),
        ObjectSurface.named("cuboid"),
    ):
        mx, my, sf = prior_maps(surf, gx, gy)
        for j, ky in enumerate(gy):
            for i, kx in enumerate(gx):
                a = analyze(ft.custom(float(kx), float(ky)), surf)
                assert MOBILITY[int(mx[j, i])] == a.mobility_x and MOBILITY[int(my[j, i])] == a.mobility_y
                assert (math.isnan(sf[j, i]) and a.arc_per_turn is None) or sf[j, i] == pytest.approx(
                    a.arc_per_turn * 1e3
                )


# ---------------------------------------------------------------- a point failing at the mold stage
@pytest.mark.slow
def test_a_point_failing_at_the_mold_stage_is_recorded_and_the_sweep_goes_on(tmp_path, capsys):
    """A 60 x 60 x 10 mm bed holds the base plate of every design (the up-front bed check passes) but no cavity
    half standing on its parting face: (0, 50) builds its fingertip, then fails at the molds stage; (50, 50) fails
    at its fingertip; the sweep records both with their stage and one-line reason, runs no episode, exits 0."""
    out = tmp_path / "out"
    args = ["sweep", "--kx", "0:50:2", "--ky", "50", *TINY, "--bed-mm", "60,60,10", "--workers", "1", "--no-plots"]
    code, stdout, err = run_cli([*args, "--cache-dir", tmp_path / "grasps", "--out", out], capsys)
    assert code == 0, err
    lines = [ln for ln in stdout.splitlines() if ln.startswith("infeasible:")]
    assert len(lines) == 2 and lines[0].startswith("infeasible: kx0_ky50 (molds): bed = 60 x 60 x 10 mm")
    assert "too small" in lines[0] and "--bed-mm" in lines[0] and lines[1].startswith("infeasible: kx50_ky50 (fing")
    assert "2 points (0 feasible), 0 episodes run" in stdout and "no best design" in stdout
    by = {r["name"]: r for r in json.loads((out / "report" / "points.json").read_text())["points"]}
    bad = by["kx0_ky50"]
    assert bad["feasible"] is False and bad["stage"] == "molds" and "\n" not in bad["reason"]
    assert bad["mold"] is None and bad["hulls"] is None and bad["n"] == 0  # no mold figures, stage 3 never ran
    assert by["kx50_ky50"]["stage"] == "fingertip" and not (out / "best").exists()
    assert not (out / "points").exists() or not any((out / "points").iterdir())  # no episode folders
    assert "Infeasible points" in (out / "report" / "summary.md").read_text()
    # a second sweep (the mold failure now from the point cache) records the same
    code, stdout, err = run_cli([*args, "--cache-dir", tmp_path / "grasps", "--out", tmp_path / "again"], capsys)
    assert code == 0 and "infeasible: kx0_ky50 (molds): bed = 60 x 60 x 10 mm" in stdout
    again = {r["name"]: r for r in json.loads((tmp_path / "again" / "report" / "points.json").read_text())["points"]}
    assert again["kx0_ky50"] == bad
