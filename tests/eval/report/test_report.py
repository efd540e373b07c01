"""Report tables (Markdown, CSV, LaTeX booktabs) and plots from a hand-written journal."""

import csv
import io
import json

import pytest

from eval.report import tables, write_report

TIPS = ["aligned", "flat"]


def _landing(patch):
    """A landing record: every finger touched 1 s, ``patch`` of it on the patch and the rest on the end."""
    return {
        "regions": ["patch", "end", "side", "back"],
        "fractions": [[patch, 1 - patch, 0.0, 0.0]] * 4,
        "contact_time": [1.0] * 4,
        "normal": [[1.0, 0.0, 0.0]] * 4,
        "patch_fraction": patch,
        "samples": [[0, 12.0, 0.0, 0.0], [1, 11.0, 0.0, 10.0]],
    }


def journal(path, rows, tips=TIPS):
    import fingertips as ft

    cfg = {
        "fingertips": [ft.preset(t).to_dict() for t in tips],
        "objects": [{"name": "cylinder"}, {"name": "ball"}],
        "tilts": [0.0, 180.0],
        "episode": {"cap_s": 35.0},
        "policy": "hold",
        "seed": 0,
    }
    lines = [{"type": "header", "config": cfg, "config_hash": "x"}]
    for i, (tip, obj, tilt, rot, dur, term, *cand) in enumerate(rows):
        lines.append(
            {
                "type": "episode",
                "key": f"{tip}|{obj}|{tilt:g}|{i}",
                "tip": tip,
                "object": obj,
                "tilt": tilt,
                "index": i,
                "seed": i,
                "n_grasps": 3,
                "candidate": cand[0] if cand else None,
                "summary": {
                    "rot_turns": rot,
                    "duration": dur,
                    "termination": term,
                    "success": dur >= 10 and abs(rot) >= 0.15,
                    "ttft": 10.0 if abs(rot) >= 1 else None,
                    "drift": 0.1,
                    "q_mean": 1e-3,
                    "migration": [0.001, 0.002, 0.0, 0.0],
                    "landing": _landing(0.8 if tip == "aligned" else 0.25),
                },
            }
        )
    path.mkdir(parents=True, exist_ok=True)
    (path / "journal.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))


def test_tables_in_the_papers_formats(tmp_path):
    journal(
        tmp_path,
        [
            ("aligned", "cylinder", 0.0, 2.5, 35.0, "timeout"),
            ("aligned", "cylinder", 0.0, 2.7, 35.0, "timeout"),
            ("aligned", "ball", 180.0, 0.5, 20.0, "fell"),
            ("flat", "cylinder", 0.0, 1.0, 12.0, "fell"),
            ("flat", "ball", 180.0, 0.1, 5.0, "fell"),
            ("flat", "ball", 180.0, 0.0, 35.0, "timeout"),
        ],
    )
    swap, per_tilt, extra, landing, differs, *cells = tables(tmp_path)
    assert swap.columns == ["Rot", "Std", "Best", "TTT", "TTFT", "SR", "n", "Slide (mm)", "Tilt (deg)", "Ended early"]
    md = swap.markdown()
    # Std is the sample standard deviation (n - 1)
    assert "| aligned | **1.90** | 1.22 | **2.70** | **30.0** | **10.0** | **100%** |" in md  # ties are all bold
    assert "| flat | 0.37 | 0.55 | 1.00 | 17.3 | **10.0** | 33% |" in md
    rows = list(csv.reader(io.StringIO(swap.csv())))
    assert rows[0] == [
        "Fingertip",
        "Rot",
        "Std",
        "Best",
        "TTT",
        "TTFT",
        "SR",
        "n",
        "Slide (mm)",
        "Tilt (deg)",
        "Ended early",
    ]
    aligned = dict(zip(rows[0], rows[1]))
    assert float(aligned["Rot"]) == pytest.approx(1.9) and float(aligned["SR"]) == 1.0
    assert float(aligned["TTT"]) == pytest.approx(30.0)
    tex = swap.latex()
    assert r"\toprule" in tex and r"\midrule" in tex and r"\bottomrule" in tex and r"\textbf{1.90}" in tex
    assert r"33\%" in tex and r"\textbf{100\%}" in tex
    # per-tilt: grouped by tilt, Rot/TTT per object, SR/Timeout/Early
    assert per_tilt.columns == ["Rot", "TTT", "Rot", "TTT", "SR", "Timeout", "Early", "n", "Slide (mm)", "Tilt (deg)"]
    lab = [r[0] for r in per_tilt.rows]
    assert lab == [["0°", "aligned"], ["0°", "flat"], ["180°", "aligned"], ["180°", "flat"]]
    flat180 = per_tilt.rows[3][1]
    assert flat180[4:7] == [0.0, 1, 1] and flat180[7] == 2  # SR, timeouts, early; n = 2 episodes
    ptex = per_tilt.latex()
    assert r"\multicolumn{2}{c}{Cylinder}" in ptex and r"\cmidrule(lr){3-4}" in ptex and r"180\textdegree{}" in ptex
    assert extra.rows[0][1][-6:-2] == [1.0, 2.0, 0.0, 0.0]  # migration in mm
    assert {t.name for t in cells} == {"swap_cylinder_0", "swap_ball_180", "landing_cylinder_0", "landing_ball_180"}
    # landing: contact-time weighted region fractions per tip, patch share per finger
    assert landing.columns[:4] == ["Patch", "End", "Sides", "Back"]
    assert landing.rows[0][1][0] == pytest.approx(0.8) and landing.rows[1][1][0] == pytest.approx(0.25)
    assert landing.rows[0][1][4:8] == pytest.approx([0.8] * 4)
    # what else differs: the tips' masses and their grasps per cell
    mass = {r[0][0]: r[1][0] for r in differs.rows}
    assert 10 < mass["aligned"] < 20 and mass["aligned"] != mass["flat"]


def test_compare_against_a_reference_is_paired_by_start_grasp(tmp_path):
    """Candidates 0..5 on both tips; aligned - stock per candidate is 1.8 + 0.1 c, so the paired mean is 2.05 and
    the sign-flip p is exact: only the all-plus and all-minus patterns of the six differences reach it (2/64).
    Candidate 6 is played by stock alone: it is not a pair and changes nothing."""
    rows = [("stock", "cylinder", 0.0, 0.2 + 0.1 * c, 35.0, "timeout", c) for c in range(7)]
    rows += [("aligned", "cylinder", 0.0, 2.0 + 0.2 * c, 35.0, "timeout", c) for c in range(6)]
    journal(tmp_path, rows, tips=["stock", "aligned"])
    cmp = next(t for t in tables(tmp_path) if t.name == "compare")
    ((label, vals),) = cmp.rows
    assert label == ["aligned", "paired"]
    n_pairs, d_rot, lo, hi, p = vals[:5]
    assert n_pairs == 6 and d_rot == pytest.approx(2.05) and lo < 2.05 < hi
    assert p == pytest.approx(2 / 64)
    assert vals[5] == pytest.approx(0.0)  # both succeed every time: no SR difference
    assert vals[-2] == "yes" and vals[-3] > 0 and vals[-1] == ""  # the Rot CI excludes 0 (p agrees); the MDE
    assert "+0%" in cmp.markdown() and "paired by start grasp" in cmp.title


def test_compare_without_shared_starts_is_labelled_unpaired(tmp_path):
    rows = [("stock", "cylinder", 0.0, 0.2 + 0.1 * i, 35.0, "timeout") for i in range(6)]
    rows += [("aligned", "cylinder", 0.0, 2.0 + 0.1 * i, 35.0, "timeout") for i in range(6)]
    journal(tmp_path, rows, tips=["stock", "aligned"])
    cmp = next(t for t in tables(tmp_path) if t.name == "compare")
    ((label, vals),) = cmp.rows
    assert label == ["aligned", "UNPAIRED"]
    assert vals[1] == pytest.approx(1.8) and vals[2] < 1.8 < vals[3] and vals[4] < 0.01


def test_write_report_files(tmp_path):
    journal(tmp_path, [("aligned", "cylinder", 0.0, 1.5, 35.0, "timeout"), ("flat", "cylinder", 0.0, 0.2, 8.0, "fell")])
    files = {p.name for p in write_report(tmp_path)}
    assert {
        "swap.md",
        "swap.csv",
        "swap.tex",
        "per_tilt.tex",
        "report.md",
        "episodes.csv",
        "sr_rot.png",
        "per_tilt.png",
        "landing.png",
        "landing.md",
        "differs.md",
    } <= files
    assert (tmp_path / "report" / "sr_rot.png").read_bytes()[:4] == b"\x89PNG"
    first = (tmp_path / "report" / "swap.tex").read_bytes()
    write_report(tmp_path)
    assert (tmp_path / "report" / "swap.tex").read_bytes() == first


def test_cli_report_command(tmp_path, capsys):
    import cli

    journal(tmp_path / "run", [("aligned", "cylinder", 0.0, 1.5, 35.0, "timeout")])
    with pytest.raises(SystemExit) as exc:
        cli.main(["report", str(tmp_path / "run"), "--no-plots"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "| aligned |" in out and "report:" in out
    assert not (tmp_path / "run" / "report" / "sr_rot.png").exists()
    with pytest.raises(SystemExit) as exc:
        cli.main(["report", str(tmp_path / "empty")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("tipcast: error: no results journal") and len(err.strip().splitlines()) == 1
