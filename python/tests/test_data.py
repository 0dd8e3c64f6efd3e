"""Results in the shapes Python users analyse: the readers of run, compare,
sweep and tune folders, to_pandas() on what run and compare return, and
sweep and tune from Python writing the command's own bytes."""

import filecmp
import math
import os

import numpy as np
import pytest

import entrap
from entrap.data import Table


def test_read_run_gives_the_folder_as_tables(cli, tmp_path):
    out = tmp_path / "run"
    cli("run", "paper-two-targets", "--seed", "4", "--steps", "60", "--no-render", "-q", "--out", str(out))
    r = entrap.read_run(out)
    assert r.metrics["steps"] == 60 and r.run["seed"] == 4
    assert len(r.steps) == 61                        # metrics.csv: steps 0 to 60
    assert len(r.trace) == 61 * 14                   # 12 agents and 2 targets per step
    agents = r.trace[r.trace["kind"] == "agent"] if entrap.has_pandas() else None
    # The numbers are the run's own: the run from Python gives the same positions.
    mine = entrap.run("paper-two-targets", seed=4, set={"steps": 60}, trace=True)
    if agents is not None:
        last = agents[agents["step"] == 60].sort_values("id")
        assert np.array_equal(last[["x", "y"]].to_numpy(), mine.trace["positions"][60])
    # to_pandas() of run() gives trace.csv's rows in its order and values
    # (the targets' velocities are not in run()'s trace: NaN there).
    t = mine.to_pandas().trace
    assert len(t) == len(r.trace)
    agent_rows = np.asarray(t["kind"]) == "agent"
    for col in ("step", "id", "x", "y", "vx", "vy", "target"):
        a, b = np.asarray(t[col], dtype=float), np.asarray(r.trace[col], dtype=float)
        if col in ("vx", "vy", "target"):
            a, b = a[agent_rows], b[agent_rows]
        assert np.array_equal(a, b, equal_nan=True), col


def test_compare_to_pandas_matches_the_compare_folder(cli, tmp_path):
    out = tmp_path / "cmp"
    cli("compare", "paper-two-targets", "--seeds", "4", "--steps", "120", "--no-replay", "-q", "--out", str(out))
    folder = entrap.read_compare(out)
    mine = entrap.compare("paper-two-targets", ["agent", "grn"], seeds=4, set={"steps": 120}).to_pandas()
    assert len(folder.runs) == len(mine.runs) == 8
    for col in folder.runs.columns:
        if col == "controller":
            assert list(folder.runs[col]) == list(mine.runs[col])
        else:
            assert np.allclose(np.asarray(folder.runs[col], float), np.asarray(mine.runs[col], float), equal_nan=True, rtol=0, atol=0), col
    assert set(folder.aggregate.columns) >= {"indicator", "controller", "mean", "ci95_lo", "ci95_hi"}
    assert len(folder.aggregate) == len(mine.aggregate)
    assert folder.summary["controllers"] == ["agent", "grn"]


def test_sweep_from_python_writes_the_commands_bytes(cli, tmp_path):
    by_cli, by_py = tmp_path / "cli", tmp_path / "py"
    cli("sweep", "paper-two-targets", "--vary", "agents.count=6,12", "--controllers", "agent,grn", "--seeds", "2", "--steps", "40",
        "-q", "--out", str(by_cli))
    s = entrap.sweep("paper-two-targets", vary={"agents.count": [6, 12]}, controllers=["agent", "grn"], seeds=2, steps=40, out=by_py)
    for name in ("runs.csv", "aggregate.csv", "tests.csv"):
        assert filecmp.cmp(by_cli / name, by_py / name, shallow=False), name
    assert len(s.runs) == 2 * 2 * 2
    assert list(s.runs.columns)[:3] == ["agents.count", "controller", "seed"]
    with pytest.raises(entrap.ScenarioError, match="agents.cuont=6: unknown key"):
        entrap.sweep(vary={"agents.cuont": [6]}, seeds=1, steps=10, out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_tune_from_python_and_its_folder(tmp_path):
    t = entrap.tune("paper-two-targets", params={"controller.agent.v_f": (0.5, 2)},
                    minimize="mean(first_step_all_targets_entrapped_at_once)", seeds=2, steps=80, budget=16, holdout=2,
                    out=tmp_path / "tune")
    assert t.result["evaluations"] == 16 and len(t.evaluations) == 16
    assert "v_f" in t.best
    assert len(t.holdout) == 2 and t.result["holdout_better"] in ("best", "defaults")
    again = entrap.read_tune(tmp_path / "tune")
    assert again.best == t.best


def test_readers_refuse_other_folders_in_one_line(tmp_path):
    (tmp_path / "empty").mkdir()
    for reader, what in ((entrap.read_run, "run.json"), (entrap.read_compare, "compare.json"), (entrap.read_sweep, "sweep.json"),
                         (entrap.read_tune, "tune.json")):
        with pytest.raises(ValueError, match="not a .* folder \\(no " + what):
            reader(tmp_path / "empty")
    with pytest.raises(ValueError, match="not a folder"):
        entrap.read_run(tmp_path / "missing")
    cut = tmp_path / "cut.csv"
    cut.write_text("a,b\n1,2\n3,4\n5,")  # a last line cut by a kill is dropped
    t = entrap.read_table(cut)
    assert len(t) == 2


def test_tables_without_pandas_are_numpy_columns(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("name,value,when\nagent,0.1,\ngrn,2.5,7\n")
    t = Table((k, v) for k, v in [("a", np.array([1.0, 2.0]))])
    assert len(t) == 2 and t.columns == ["a"]
    # The parser itself, whatever read_table returns here.
    from entrap import data
    rows = data._column(["0.1", "", "3"])
    assert rows.dtype == float and math.isnan(rows[1]) and rows[2] == 3.0
    assert data._column(["agent", "grn"]).dtype.kind == "U"
    if entrap.has_pandas():
        df = entrap.read_table(p)
        assert list(df["value"]) == [0.1, 2.5] and math.isnan(df["when"][0])


def test_report_from_python(cli, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "sweep"
    cli("sweep", "paper-two-targets", "--vary", "agents.count=6,12", "--controllers", "agent", "--seeds", "2", "--steps", "30", "-q",
        "--out", str(out))
    written = entrap.report(out, out=tmp_path / "report")
    assert os.path.exists(os.path.join(written, "report.md"))
    with pytest.raises(ValueError):
        entrap.report(tmp_path / "nothing-here")
