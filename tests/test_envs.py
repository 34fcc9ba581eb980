"""The paper's scenario for outside learners: the batched API and the PettingZoo envs.

The equivalence test is the one that matters: the tabular QLEARN of examples/, driving
every robot from outside through the public API, must give the engine's own Q-tables and
iterations bit for bit (same seed, same draws). The rest checks PettingZoo's conventions
with its own test functions, and the errors a user meets first.
"""
from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, seed_test

from conftest import ROOT
from roleswitch_sim.envs import roleswitch_v0
from roleswitch_sim.envs.batched import RoleSwitchBatch


def _example():
    spec = importlib.util.spec_from_file_location("tabular_qlearn", ROOT / "examples" / "tabular_qlearn.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tabular_qlearn"] = mod
    spec.loader.exec_module(mod)
    return mod


def _engine_training(map_name: str, robots: int, seed: int, trials: int):
    from roleswitch_robot.core.params import with_reward_fn
    from roleswitch_robot.core.teams import qlearn_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run import run_trials
    from roleswitch_sim.world.state import Worlds
    spec = load_map(map_name)
    w = Worlds(spec, qlearn_team(robots), 1, seed=seed, params=with_reward_fn(spec.robot_params(), "R4"))
    lengths: list[int] = []
    run_trials(w, trials, lengths)
    return w.Q[0].copy(), lengths


def test_an_outside_tabular_qlearn_is_the_engines_own_bit_for_bit():
    """examples/tabular_qlearn.py on map 3, 10 trials (tables, rates and random streams
    carried from trial to trial): the engine's tables and iterations."""
    q_engine, it_engine = _engine_training("map3", 6, 1, 10)
    q_outside, it_outside = _example().train("map3", 6, 1, 10)
    assert it_outside == it_engine
    assert np.array_equal(q_outside, q_engine)
    assert not np.array_equal(q_engine, RoleSwitchBatch(map="map3", robots=6, seed=1).initial_q[0])  # it learned


@pytest.mark.parametrize("map_name, observation, sensor", [("map3", "state", "all_round"), ("lab", "state", "camera"),
                                                          ("lab", "percept", "camera_real")])
def test_pettingzoo_api_tests_pass(map_name, observation, sensor):
    kw = {"map": map_name, "observation": observation, "sensor": sensor}
    api_test(roleswitch_v0.env(max_iterations=3000, **kw), num_cycles=400)
    parallel_api_test(roleswitch_v0.parallel_env(max_iterations=3000, **kw), num_cycles=400)
    seed_test(lambda: roleswitch_v0.env(max_iterations=2000, **kw), num_cycles=200)


def test_agents_act_only_when_due_and_a_dead_robot_waits():
    """Parallel env with a random policy on map 1 to its end: every step has a due agent, a
    robot is never due while dead, a repaired robot's first decision is a start, and the
    durations add up to the iterations between decisions."""
    env = roleswitch_v0.parallel_env(map="map1", robots=6, seed=3, max_iterations=20000)
    rng = np.random.default_rng(0)
    obs, infos = env.reset()
    assert all(i["due"] and i["reason"] == "start" for i in infos.values())
    last = dict.fromkeys(env.agents, 0)
    was_dead, dead_seen, restarts = set(), 0, 0
    while env.agents:
        actions = {a: int(rng.integers(3)) for a in env.agents if infos[a]["due"]}
        obs, rewards, terms, truncs, infos = env.step(actions)
        if not env.agents:
            break
        assert any(i["due"] for i in infos.values())
        for a, i in infos.items():
            assert not (i["due"] and not i["alive"])
            if not i["alive"]:
                dead_seen += 1
                was_dead.add(a)
            if i["due"]:
                if a in was_dead and i["alive"]:
                    assert i["reason"] == "start"
                    was_dead.discard(a)
                    restarts += 1
                elif i["reason"] != "start":
                    assert i["duration"] == i["iteration"] - last[a]
                last[a] = i["iteration"]
            else:
                assert rewards[a] == 0.0
    assert dead_seen > 0 and restarts > 0
    assert all(terms.values()) or all(truncs.values())


def test_the_aec_turn_goes_to_due_agents_only():
    env = roleswitch_v0.env(map="map1", robots=4, seed=2, max_iterations=3000)
    env.reset()
    turns = set()
    for _agent in env.agent_iter(max_iter=2000):
        obs, reward, terminated, truncated, info = env.last()
        if terminated or truncated:
            env.step(None)
            continue
        assert info["due"] and info["alive"]
        turns.add(info["reason"])
        env.step(int(obs[4]))          # keep the held role
    assert "start" in turns and len(turns) >= 2      # and later reasons (timeout, event, triggers)


def test_the_batch_runs_each_world_as_alone():
    """World 2 of a batch of 3 makes the decisions that world id 2 makes alone, under a
    policy that reads only its own world."""
    def run(batch, b):
        d, log = batch.reset(), []
        while not d.done[b]:
            log.append((int(d.iteration[b]), d.due[b].tolist(), d.state[b].tolist(), d.reward[b].tolist()))
            roles = (d.state * 7 + d.iteration[:, None] + np.arange(batch.N)) % 3
            d = batch.step(roles)
        return log + [(int(d.iteration[b]), d.reward[b].tolist())]
    together = RoleSwitchBatch(map="map4", robots=4, worlds=3, seed=5, max_iterations=4000)
    alone = RoleSwitchBatch(map="map4", robots=4, worlds=1, seed=5, world_ids=[2], max_iterations=4000)
    a, b = run(together, 2), run(alone, 0)
    assert len(a) > 20 and a == b


@pytest.mark.parametrize("kwargs, message", [
    ({"map": "nowhere"}, "map"),
    ({"robots": 0}, "robots must be a team size >= 1, got 0"),
    ({"robots": 2, "team": 2}, "not both"),
    ({"reward": "R9"}, "unknown reward 'R9'"),
    ({"observation": "pixels"}, "unknown observation 'pixels'"),
    ({"sensor": "lidar"}, "unknown sensor 'lidar'"),
])
def test_bad_arguments_get_a_one_line_error(kwargs, message):
    with pytest.raises(ValueError, match=message) as e:
        roleswitch_v0.parallel_env(**kwargs)
    assert "\n" not in str(e.value)


def test_bad_actions_and_a_step_after_the_end_are_refused():
    env = roleswitch_v0.parallel_env(map="lab", max_iterations=50)
    obs, infos = env.reset(seed=1)
    with pytest.raises(ValueError, match="robot_1: action 3 outside the roles 0..2"):
        env.step({"robot_1": 3, "robot_2": 0})
    with pytest.raises(ValueError, match="robot_2 is due"):
        env.step({"robot_1": 0})
    while env.agents:
        env.step({a: 0 for a in env.agents})
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step({"robot_1": 0})
    aec = roleswitch_v0.env(map="lab")
    aec.reset(seed=1)
    with pytest.raises(Exception, match="action|outside"):
        aec.step(7)


def test_rgb_array_is_the_top_down_picture():
    env = roleswitch_v0.parallel_env(map="lab", render_mode="rgb_array")
    env.reset(seed=1)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0
