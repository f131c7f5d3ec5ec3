"""Stepping from Python: the paper law written in Python reproduces the built-in run, and a
batch of one is a Sim."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import twmr


def load_example(root, name):
    path = root / "python" / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("rate", [0, 100])
def test_the_paper_law_in_python_reproduces_the_built_in_run(root, rate):
    example = load_example(root, "paper_law")
    scene = root / "scenes" / "circle.toml"
    overrides = {"duration": 8.0, "ground.mu": 0.2, "controller.rate": rate}
    builtin = twmr.run(scene, set=overrides)
    gains = twmr.Sim(scene, set=overrides).scene["controller"]
    in_run = twmr.run(scene, set=overrides, law=example.Backstepping(gains))
    stepped = example.stepped(scene, overrides)
    expected = builtin.summary["metrics"]["rmse_position"]
    assert expected > 0.01  # a run with something to track
    assert abs(in_run.summary["metrics"]["rmse_position"] - expected) <= 1e-9
    assert abs(stepped - expected) <= 1e-9
    assert np.allclose(in_run.columns["x"], builtin.columns["x"], rtol=0, atol=1e-9)


def test_stepping_the_built_in_controller_is_the_run(root):
    scene = root / "scenes" / "slip_step.toml"
    sim = twmr.Sim(scene, set={"duration": 2.0})
    while not sim.done:
        sim.step()
    run = twmr.run(scene, set={"duration": 2.0})
    assert sim.summary()["metrics"] == run.summary["metrics"]
    assert sim.status == ("completed", "")
    # Once ended, a step changes nothing.
    before = sim.observation.copy()
    assert sim.step(twmr.Torque(1.0, 1.0)) == before


def test_a_recorded_sim_writes_the_files_of_the_command_line(root, twmr_bin, tmp_path):
    import subprocess

    scene = root / "scenes" / "slip_step.toml"
    subprocess.run(
        [str(twmr_bin), "run", str(scene), "--set", "duration=1.5", "--out", str(tmp_path / "cli")],
        check=True,
        capture_output=True,
    )
    sim = twmr.Sim(scene, set={"duration": 1.5}, record=tmp_path / "py")
    while not sim.done:
        sim.step()
    written = sim.finish()
    assert written["summary"]["status"] == "completed"
    for name in ("slip_step.csv", "slip_step.summary.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert (tmp_path / "py" / "slip_step.rrd").stat().st_size > 10_000
    # Ended early: written as interrupted.
    sim = twmr.Sim(scene, set={"duration": 1.5}, record=tmp_path / "early", rrd=False)
    sim.step(n=100)
    assert sim.finish()["summary"]["status"] == "interrupted"
    assert not (tmp_path / "early" / "slip_step.rrd").exists()


def test_observations_have_named_fields_in_the_documented_units(root):
    sim = twmr.Sim(root / "scenes" / "circle_on_path.toml")
    obs = sim.step(twmr.Velocity(1.0, 0.1), n=100)
    assert obs.t == pytest.approx(0.1, abs=1e-12)
    assert obs.v == pytest.approx(1.0, abs=0.05)
    assert obs.normal_force.shape == (2,)
    assert 20.0 < obs.normal_force[0] < 60.0
    assert twmr.FIELDS["normal_force"].unit == "N"
    assert twmr.FIELDS["normal_force"].values == 2
    assert obs["x"] == obs.x
    # Every field is filled: the row is as wide as its fields.
    assert obs.as_record().dtype == twmr.OBSERVATION_DTYPE
    assert all(np.all(np.isfinite(obs[name])) for name in twmr.FIELDS)
    assert obs.as_record().slip_ratio.tolist() == obs.slip_ratio.tolist()
    assert obs.torque.tolist() != [0.0, 0.0] and obs.slipping.tolist() == [0.0, 0.0]


def test_a_batch_of_one_is_the_sim_bit_for_bit(root):
    scene = root / "scenes" / "slip_step.toml"
    sim = twmr.Sim(scene, set={"duration": 1.0})
    batch = twmr.SimBatch([(scene, {"duration": 1.0})])
    for i in range(200):
        action = (0.6 + 0.001 * i, 0.05)
        a = sim.step(twmr.Velocity(*action))
        b = batch.step(np.array([action]))[0]
        assert a.values == b.values
    assert batch.summary(0)["metrics"] == sim.summary()["metrics"]


def test_a_batch_restarts_one_run_with_new_values(root):
    scene = root / "scenes" / "slip_step.toml"
    batch = twmr.SimBatch([scene, scene])
    batch.step(kind="builtin", n=500)
    first = batch.reset_run(1, set={"ground.mu": 0.3})
    assert first.t == 0.0
    assert batch.observations.t[0] == pytest.approx(0.5)
    assert batch.observations.surface_mu[1][0] == pytest.approx(0.3)
    with pytest.raises(twmr.TwmrError, match="physics"):
        batch.reset_run(0, set={"physics.substeps": 8})
    with pytest.raises(IndexError):
        batch.status(2)
