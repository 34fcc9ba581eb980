"""Checkpoints of learning on the graph : what each process writes at a
trial boundary, and which trial a rerun resumes from when files are missing or torn."""
from __future__ import annotations

import numpy as np
import pytest

from roleswitch_robot import checkpoint as ck
from roleswitch_robot.core.states import FEASIBLE_STATES

FEASIBLE = list(FEASIBLE_STATES)


def write_trial(root, k, robots=2, q=None):
    q = np.random.default_rng(k).normal(size=(48, 3)) if q is None else q
    ck.save_world(root, k, robots, list(range(2 * robots)), [{"trial": t, "iterations": 100 + t} for t in range(k)])
    for i in range(1, robots + 1):
        ck.save_learner(root, k, i, q, {"map": "lab"}, 2**64 - i)
        ck.save_behaviour(root, k, i, 12345 + i)
    return q


def test_each_file_round_trips_bit_for_bit(tmp_path):
    q = write_trial(tmp_path, 2)
    q2, prov, k, stream = ck.load_learner(ck.learner_path(tmp_path, 2, 1))
    assert np.array_equal(q2[FEASIBLE], q[FEASIBLE]) and k == 2 and stream == 2**64 - 1 and prov["map"] == "lab"
    assert ck.load_behaviour(ck.behaviour_path(tmp_path, 2, 2)) == (2, 12347)
    doc = ck.load_world(ck.world_path(tmp_path, 2))
    assert doc["streams"] == [0, 1, 2, 3] and [r["trial"] for r in doc["curve"]] == [0, 1]


def test_the_resume_point_is_the_last_trial_whose_files_all_load(tmp_path):
    assert ck.resume_point(tmp_path, 2) == (0, [])                 # nothing yet: start afresh
    write_trial(tmp_path, 1)
    write_trial(tmp_path, 2)
    assert ck.resume_point(tmp_path, 2) == (2, [])
    ck.behaviour_path(tmp_path, 2, 2).unlink()                      # a crash before robot 2 wrote trial 2
    k, problems = ck.resume_point(tmp_path, 2)
    assert k == 1 and len(problems) == 1 and "robot2.behaviour.json: cannot read" in problems[0]


def test_a_torn_checkpoint_never_loads_and_the_previous_one_is_used(tmp_path):
    write_trial(tmp_path, 1)
    write_trial(tmp_path, 2)
    torn = ck.learner_path(tmp_path, 2, 1)
    text = torn.read_text()
    torn.write_text(text[:len(text) // 2])
    with pytest.raises(ck.CheckpointError, match="robot1.yaml"):
        ck.load_learner(torn)
    k, problems = ck.resume_point(tmp_path, 2)
    assert k == 1 and "trial 2 not used" in problems[0] and "robot1.yaml" in problems[0]
    world = ck.world_path(tmp_path, 1)
    world.write_text(world.read_text()[:40])
    k, problems = ck.resume_point(tmp_path, 2)
    assert k == 0 and "world.json: torn or not JSON" in problems[1]


def test_a_policy_is_not_a_checkpoint_and_bad_fields_are_named(tmp_path):
    from roleswitch_robot.core.policy import save_policy
    save_policy(tmp_path / "p.yaml", np.zeros((48, 3)), {"map": "lab"})
    with pytest.raises(ck.CheckpointError, match="a policy, not a checkpoint"):
        ck.load_learner(tmp_path / "p.yaml")
    ck.save_behaviour(tmp_path, 3, 1, 7)
    path = ck.behaviour_path(tmp_path, 3, 1)
    path.write_text(path.read_text().replace('"robot_stream": 7', '"robot_stream": -7'))
    with pytest.raises(ck.CheckpointError, match="robot_stream: expected a stream state"):
        ck.load_behaviour(path)


def test_the_command_prints_the_resume_point_and_names_what_it_skipped(tmp_path, capsys):
    write_trial(tmp_path, 1)
    (tmp_path / "trial_2").mkdir()
    assert ck.main(["resume-point", str(tmp_path), "--robots", "2"]) == 0
    out = capsys.readouterr()
    assert out.out.strip() == "1" and "trial 2 not used" in out.err

