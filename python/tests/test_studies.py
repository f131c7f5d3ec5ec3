"""`twmr.run` against the command line, and errors that name the key."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

import twmr

SET = {"ground.mu": 0.2, "duration": 3.0}


def test_run_writes_the_csv_of_the_command_line_bit_for_bit(root, twmr_bin, tmp_path):
    scene = root / "scenes" / "slip_step.toml"
    cli = tmp_path / "cli"
    subprocess.run(
        [str(twmr_bin), "run", str(scene), "--no-rrd", "--out", str(cli)]
        + [a for k, v in SET.items() for a in ("--set", f"{k}={v}")],
        check=True,
        capture_output=True,
    )
    ours = twmr.run(scene, set=SET, out=tmp_path / "py")
    expected = (cli / "slip_step.csv").read_bytes()
    assert ours.csv_path.read_bytes() == expected
    # The arrays are the CSV's values, and the summary the CLI's.
    header = expected.splitlines()[0].decode().split(",")
    table = np.genfromtxt(cli / "slip_step.csv", delimiter=",", skip_header=1)
    assert len(ours.columns) == len(header)
    assert np.array_equal(ours.columns["x"], table[:, header.index("x [m]")])
    assert ours.units["x"] == "m"
    cli_summary = json.loads((cli / "slip_step.summary.json").read_text())
    assert ours.summary["metrics"] == cli_summary["metrics"]
    assert ours.summary["status"] == "completed"


def test_run_without_out_leaves_no_paths_but_the_columns(root):
    result = twmr.run(root / "scenes" / "circle.toml", set={"duration": 0.5})
    assert result.csv_path is None
    assert result.columns["t"][-1] == pytest.approx(0.5, abs=1e-9)


def test_a_bad_key_raises_the_command_lines_message(root, twmr_bin, tmp_path):
    scene = root / "scenes" / "circle.toml"
    cli = subprocess.run(
        [str(twmr_bin), "run", str(scene), "--set", "ground.muu=0.3", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert cli.returncode == 2
    with pytest.raises(twmr.TwmrError) as raised:
        twmr.Sim(scene, set={"ground.muu": 0.3})
    message = str(raised.value)
    assert "ground.muu" in message
    assert f"error: {message}" in cli.stderr
    with pytest.raises(twmr.TwmrError, match="ground.muu"):
        twmr.run(scene, set={"ground.muu": 0.3})


def test_a_law_that_raises_stops_the_run_with_its_exception(root):
    def law(obs, dt):
        if obs.t > 0.1:
            raise ZeroDivisionError("the law's own")
        return twmr.Velocity(obs.v_ref, obs.omega_ref)

    with pytest.raises(ZeroDivisionError, match="the law's own"):
        twmr.run(root / "scenes" / "circle.toml", set={"duration": 1.0}, law=law)


def test_a_sweep_runs_the_files_of_the_command_line(root, tmp_path):
    def sweep():
        return twmr.sweep(
            root / "scenes" / "slip_step.toml",
            out=tmp_path,
            vary={"ground.mu": [0.1, 0.7]},
            set={"duration": 3.5, "ground.patches": []},
            jobs=1,
        )

    result = sweep()
    assert (result.done, result.failed, result.runs) == (2, 0, 2)
    assert list(result.table["status"]) == ["completed", "completed"]
    assert result.table["slip_time_right"][0] > result.table["slip_time_right"][1]  # ice slips
    # Run again: both are kept, with the same table.
    again = sweep()
    assert np.array_equal(again.table["rmse_position"], result.table["rmse_position"])


def test_a_tune_gives_the_command_lines_result(root, twmr_bin, tmp_path):
    scene = root / "scenes" / "circle_on_path.toml"
    file = tmp_path / "one.toml"
    file.write_text(
        'name = "one"\n[set]\nduration = 6.0\ninitial.x = 11.0\n'
        "[parameters]\ncontroller.k2 = { min = 0.1, max = 10.0, log = true }\n"
        '[[objective]]\nmetric = "rmse_position"\n'
        '[optimizer]\nmethod = "cmaes"\nevaluations = 17\nseed = 1\n'
        f'[[case]]\nscene = "{scene}"\n'
    )
    result = twmr.tune(file, out=tmp_path / "py", jobs=2)
    subprocess.run(
        [str(twmr_bin), "tune", str(file), "--out", str(tmp_path / "cli"), "--jobs", "1"],
        check=True,
        capture_output=True,
    )
    assert not result.interrupted
    assert len(result.evaluations["evaluation"]) == 17
    assert 0.1 <= result.best["controller.k2"] <= 10.0
    assert result.best_score < result.evaluations["score"][0]  # better than the default gain
    for name in ("best.toml", "evaluations.csv"):
        py = (tmp_path / "py" / "one.tune" / name).read_bytes()
        assert py == (tmp_path / "cli" / "one.tune" / name).read_bytes(), name


def test_ctrl_c_stops_a_run_as_the_command_line_does(root, tmp_path):
    script = f"""
import os, signal, threading, twmr
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    twmr.run({str(root / "scenes" / "circle.toml")!r}, set={{"duration": 600.0}}, out={str(tmp_path)!r})
    print("not interrupted")
except KeyboardInterrupt:
    print("KeyboardInterrupt")
"""
    import sys

    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "KeyboardInterrupt", out
    summary = json.loads((tmp_path / "circle.summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert 500 < summary["steps"] < 600_000  # stopped within the run
