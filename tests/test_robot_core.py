"""Robot core: triggers, states, Q-learner, FSAs, team rules, policy files (no ROS)."""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
import yaml

from roleswitch_robot.core import fsa
from roleswitch_robot.core import params as pm
from roleswitch_robot.core import qlearner as ql
from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.layout import (
    R_BASE_KNOWN,
    R_BASE_X,
    R_BASE_Y,
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_FSA,
    R_HOLDING,
    R_ITER,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_QL_BITS,
    R_QL_DECISIONS,
    R_QL_EXPLORATION_RATE,
    R_QL_LEARNING_RATE,
    R_QL_PREV_A,
    R_QL_PREV_S,
    R_QL_REASON,
    R_ROLE,
    R_STATUS,
    R_V,
    R_W,
    new_robot_row,
)
from roleswitch_robot.core.percept import (
    KIND_BASE,
    KIND_ENEMY,
    KIND_MARKER,
    KIND_MINE,
    KIND_ROBOT_ALIVE,
    KIND_ROBOT_DEAD,
    percept_from_blobs,
)
from roleswitch_robot.core.policy import FORMAT, PolicyError, load_policy, parse_policy, q_to_dict, save_policy
from roleswitch_robot.core.robot import robot_step
from roleswitch_robot.core.roles import FORAGER, MECHANIC, ROLES, SOLDIER
from roleswitch_robot.core.schemas import intercept_point
from roleswitch_robot.core.states import (
    COMMON_STATES,
    FEASIBLE_NAMES,
    FEASIBLE_STATES,
    N_STATES,
    is_feasible,
    parse_state,
    state_index,
    state_name,
)
from roleswitch_robot.core.teams import FIXED, HANDCODED, QLEARN, handcoded_role, parse_team
from roleswitch_robot.core.triggers import detect_dead, detect_enemy, is_dieoff, is_invasion, trigger_bits_of

P = pm.RobotParams()
PA = P.array()


def test_param_index_constants_match_the_dataclass():
    for i, f in enumerate(dataclasses.fields(pm.RobotParams)):
        assert getattr(pm, "P_" + f.name.upper()) == i
    assert pm.N_PARAMS == len(dataclasses.fields(pm.RobotParams))


def test_bad_parameter_names_and_values_are_refused():
    with pytest.raises(ValueError, match="unknown robot parameter.*bogus"):
        P.replace(bogus=1)
    with pytest.raises(ValueError, match="learning_rate must be finite"):
        P.replace(learning_rate=float("nan")).array()


# ---------------------------------------------------------------- triggers
def _p(blobs):
    return percept_from_blobs(blobs, [], PA)


def test_detect_enemy_at_the_30m_boundary():
    assert detect_enemy(_p([(KIND_ENEMY, 0.0, 30.0, 1)]))
    assert not detect_enemy(_p([(KIND_ENEMY, 0.0, 30.0001, 1)]))
    assert detect_dead(_p([(KIND_ROBOT_DEAD, 1.0, 30.0, 2)]))
    assert not detect_dead(_p([(KIND_ROBOT_DEAD, 1.0, 30.01, 2)]))


def test_is_invasion_one_object_at_the_safety_margin_boundary():
    sm = P.safety_margin
    assert not is_invasion(_p([(KIND_ENEMY, 0.0, sm, 1)]), PA)         # sum == threshold: not greater
    assert is_invasion(_p([(KIND_ENEMY, 0.0, sm * 0.999, 1)]), PA)
    assert not is_dieoff(_p([(KIND_ROBOT_DEAD, 0.0, sm, 1)]), PA)
    assert is_dieoff(_p([(KIND_ROBOT_DEAD, 0.0, sm * 0.999, 1)]), PA)


def test_is_dieoff_many_far_objects_add_up():
    sm = P.safety_margin
    d = sm * 1.9   # each contributes 10000/d^2 = threshold/3.61
    three = [(KIND_ROBOT_DEAD, 0.1 * k, d, k) for k in range(3)]
    four = [(KIND_ROBOT_DEAD, 0.1 * k, d, k) for k in range(4)]
    assert not is_dieoff(_p(three), PA)
    assert is_dieoff(_p(four), PA)


def test_triggers_imply_each_other_by_construction():
    far_many = [(KIND_ENEMY, 0.0, 31.0, k) for k in range(100)]   # out of range: not detected, not summed
    p = _p(far_many)
    assert not detect_enemy(p) and not is_invasion(p, PA)


# ---------------------------------------------------------------- states
def test_27_feasible_21_infeasible_states_and_names_round_trip():
    assert N_STATES == 48
    assert len(FEASIBLE_STATES) == 27 and N_STATES - len(FEASIBLE_STATES) == 21
    assert len(COMMON_STATES) == 12
    for s in range(N_STATES):
        assert parse_state(state_name(s)) == s
    assert state_name(state_index(0b1010, SOLDIER)) == "DE1-II0-DD1-ID0/SOLDIER"
    assert not is_feasible(parse_state("DE0-II1-DD0-ID0/FORAGER"))
    assert not is_feasible(parse_state("DE1-II1-DD0-ID1/MECHANIC"))
    assert FEASIBLE_NAMES[0] == "DE0-II0-DD0-ID0/FORAGER"
    for bad in ("DE0-II0-DD0/FORAGER", "DE2-II0-DD0-ID0/FORAGER", "DE0-II0-DD0-ID0/PILOT", "x"):
        with pytest.raises(ValueError):
            parse_state(bad)


# ---------------------------------------------------------------- Q-learner
def test_one_q_update_checked_by_hand():
    q = np.ones((N_STATES, 3))
    q[5, 1] = 1.5
    q[20, :] = [1.2, 1.9, 1.4]
    new = ql.q_update(q, 5, 1, 20.0, 20, 0.1, 0.8)
    # 1.5 + 0.1 * (20 + 0.8 * 1.9 - 1.5) = 1.5 + 0.1 * 20.02 = 3.502
    assert new == pytest.approx(3.502)
    assert q[5, 1] == pytest.approx(3.502)


def test_rates_decay_once_per_trial():
    r = new_robot_row(0, 0, 0, FORAGER, QLEARN)
    prm = P.replace(learning_rate=0.3, learning_rate_decay=0.9, exploration_rate=0.2, exploration_decay=0.5).array()
    ql.start_trial(r, 0, prm)
    assert (r[R_QL_LEARNING_RATE], r[R_QL_EXPLORATION_RATE]) == pytest.approx((0.3, 0.2))
    ql.start_trial(r, 3, prm)
    assert (r[R_QL_LEARNING_RATE], r[R_QL_EXPLORATION_RATE]) == pytest.approx((0.3 * 0.729, 0.2 * 0.125))


class Bot:
    """One robot driven by scripted blob lists."""

    def __init__(self, role=FORAGER, controller=FIXED, params=P, seed=3):
        self.params = params.array()
        self.r = new_robot_row(10.0, 10.0, 0.0, role, controller)
        self.r[R_FSA] = fsa.initial_state(role)
        self.q = np.zeros((N_STATES, 3))
        self.states = _rng.stream_states(seed, [0, 1])   # its stream and its learner's
        ql.init_q(self.q, self.params, self.states, 0)
        ql.start_trial(self.r, 0, self.params)
        self.visited = np.zeros((32, 32), dtype=np.uint16)
        self.it = 0

    def step(self, blobs=(), obstacles=()):
        p = percept_from_blobs(blobs, obstacles, self.params)
        self.r[R_ITER] = self.it
        robot_step(self.r, p, self.q, self.visited, self.params, self.states, 0, 1)
        self.r[R_EV_DELIVERED] = self.r[R_EV_FIXED] = self.r[R_EV_REPAIRED] = 0.0
        self.it += 1
        return self

    @property
    def fsa(self):
        return fsa.FSA_NAMES[int(self.r[R_FSA])]


def test_learner_is_consulted_only_on_event_trigger_change_or_timeout():
    bot = Bot(controller=QLEARN, params=P.replace(exploration_rate=0.0, action_timeout=50))
    bot.step()
    assert bot.r[R_QL_DECISIONS] == 1 and bot.r[R_QL_REASON] == ql.REASON_START
    for _ in range(20):
        bot.step()
    assert bot.r[R_QL_DECISIONS] == 1                          # nothing changed: not consulted
    bot.step([(KIND_ENEMY, 0.0, 20.0, 1)])
    assert bot.r[R_QL_DECISIONS] == 2 and bot.r[R_QL_REASON] == ql.REASON_TRIGGERS
    bot.step([(KIND_ENEMY, 0.0, 19.0, 1)])
    assert bot.r[R_QL_DECISIONS] == 2                          # same trigger bits
    bot.r[R_EV_DELIVERED] = 1.0
    bot.step([(KIND_ENEMY, 0.0, 19.0, 1)])
    assert bot.r[R_QL_DECISIONS] == 3 and bot.r[R_QL_REASON] == ql.REASON_EVENT
    for _ in range(49):
        bot.step([(KIND_ENEMY, 0.0, 19.0, 1)])
    assert bot.r[R_QL_DECISIONS] == 3
    bot.step([(KIND_ENEMY, 0.0, 19.0, 1)])
    assert bot.r[R_QL_DECISIONS] == 4 and bot.r[R_QL_REASON] == ql.REASON_TIMEOUT


def test_reward_event_updates_the_previous_state_action():
    bot = Bot(controller=QLEARN, params=P.replace(exploration_rate=0.0))
    bot.step()
    s, a = int(bot.r[R_QL_PREV_S]), int(bot.r[R_QL_PREV_A])
    before = bot.q.copy()
    bot.r[R_EV_DELIVERED] = 1.0
    bot.step()
    s2 = int(bot.r[R_QL_PREV_S])
    expected = before[s, a] + 0.1 * (20.0 + 0.8 * before[s2].max() - before[s, a])
    assert bot.q[s, a] == pytest.approx(expected)


def test_fix_is_rewarded_only_as_mechanic():
    for role, rewarded in ((MECHANIC, True), (FORAGER, False)):
        bot = Bot(role=role, controller=QLEARN, params=P.replace(exploration_rate=0.0, learning_rate=1.0))
        bot.r[R_ROLE] = role
        bot.r[R_QL_PREV_S], bot.r[R_QL_PREV_A], bot.r[R_QL_BITS] = state_index(0, role), role, 0
        bot.q[:] = 0.0
        bot.r[R_EV_FIXED] = 1.0
        bot.step()
        assert (bot.q[state_index(0, role), role] == 10.0) == rewarded


def test_dead_robot_pauses_and_restarts_after_repair_keeping_its_table():
    bot = Bot(controller=QLEARN, params=P.replace(exploration_rate=0.0))
    bot.step()
    n = bot.r[R_QL_DECISIONS]
    q_before = bot.q.copy()
    bot.r[R_STATUS] = 2
    for _ in range(500):
        bot.step([(KIND_ENEMY, 0.0, 5.0, 1)])
    assert bot.r[R_QL_DECISIONS] == n and bot.r[R_V] == 0 and bot.fsa == "STOPPED"
    bot.r[R_STATUS] = 0
    bot.r[R_EV_REPAIRED] = 1.0
    bot.step()
    assert bot.r[R_QL_DECISIONS] == n + 1 and bot.r[R_QL_REASON] == ql.REASON_START
    np.testing.assert_array_equal(bot.q, q_before)   # restart: no pending update applied


def test_learning_off_is_greedy_and_frozen():
    bot = Bot(controller=QLEARN, params=P.replace(learning=0.0, exploration_rate=1.0))
    q0 = bot.q.copy()
    for k in range(200):
        bot.r[R_EV_DELIVERED] = 1.0
        bot.step([(KIND_ENEMY, 0.0, 20.0, 1)] if k % 2 else [])
        s = int(bot.r[R_QL_PREV_S])
        assert int(bot.r[R_ROLE]) == int(np.argmax(q0[s]))
    np.testing.assert_array_equal(bot.q, q0)


# ---------------------------------------------------------------- team rules
def test_homogeneous_handcoded_rules_and_priority():
    assert handcoded_role(False, False) == FORAGER
    assert handcoded_role(True, False) == SOLDIER
    assert handcoded_role(False, True) == MECHANIC
    assert handcoded_role(True, True) == SOLDIER
    bot = Bot(controller=HANDCODED)
    assert int(bot.step().r[R_ROLE]) == FORAGER
    assert int(bot.step([(KIND_ROBOT_DEAD, 0.3, 8.0, 2)]).r[R_ROLE]) == MECHANIC
    assert int(bot.step([(KIND_ROBOT_DEAD, 0.3, 8.0, 2), (KIND_ENEMY, 0.0, 25.0, 9)]).r[R_ROLE]) == SOLDIER
    assert int(bot.step([(KIND_ENEMY, 0.0, 31.0, 9)]).r[R_ROLE]) == FORAGER   # out of range


def test_team_specs():
    t = parse_team("3/1/2")
    assert t.name == "het_3_1_2" and t.roles == (0, 0, 0, 1, 2, 2) and set(t.controllers) == {FIXED}
    assert parse_team("het_2_2_2").roles == (0, 0, 1, 1, 2, 2)
    assert parse_team("homogeneous", 4).controllers == (HANDCODED,) * 4
    with pytest.raises(ValueError, match="unknown team 'pilots'"):
        parse_team("pilots")


# ---------------------------------------------------------------- FSAs
def test_soldier_herds_then_intercepts_then_herds():
    bot = Bot(role=SOLDIER)
    bot.step([(KIND_ROBOT_ALIVE, 1.0, 8.0, 2)])
    assert bot.fsa == "HERDING" and bot.r[R_W] > 0        # turns towards the group (to its left)
    bot.step([(KIND_ENEMY, -0.5, 12.0, 9)])
    assert bot.fsa == "INTERCEPT" and bot.r[R_W] < 0
    for _ in range(int(P.enemy_track_timeout) + 2):       # enemy gone (removed): track expires
        bot.step()
    assert bot.fsa == "HERDING"


def test_intercept_point_leads_a_moving_enemy():
    # enemy at (10, 0) moving +y at 0.02 m/it, robot at origin at 0.05 m/it
    x, y = intercept_point(10.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.05)
    t = y / 0.02
    assert x == 10.0 and y > 0 and math.hypot(x, y) == pytest.approx(0.05 * t)
    assert intercept_point(10.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.05) == (10.0, 0.0)   # uncatchable: aim at it


def test_mechanic_herds_then_moves_to_the_dead_robot():
    bot = Bot(role=MECHANIC)
    assert bot.step().fsa == "HERDING"
    bot.step([(KIND_ROBOT_DEAD, 0.8, 5.0, 3)])
    assert bot.fsa == "MOVE_TO_DEAD" and bot.r[R_W] > 0 and bot.r[R_V] >= 0
    assert bot.step().fsa == "HERDING"


def test_forager_full_cycle_find_mark_collect_drop():
    bot = Bot(role=FORAGER)
    assert bot.step().fsa == "EXPLORE" and bot.r[R_V] > 0
    # a mine seen while exploring: a marker is dropped next to it, FIND_OBJECT is left
    bot.step([(KIND_MINE, 0.0, 2.0, 1000), (KIND_BASE, math.pi, 8.0, 100)])
    assert bot.fsa == "MOVE_TO_MARKER" and bot.r[R_MARKER_CMD] == fsa.MARKER_PLACE
    assert (bot.r[R_MARKER_X], bot.r[R_MARKER_Y]) == pytest.approx((10.0 + 2.0 - P.marker_offset, 10.0))
    assert bot.r[R_BASE_KNOWN] == 1 and (bot.r[R_BASE_X], bot.r[R_BASE_Y]) == pytest.approx((2.0, 10.0))
    bot.step([(KIND_MARKER, 0.0, 1.0, 5000), (KIND_MINE, 0.0, 1.3, 1000)])
    assert bot.fsa == "MOVE_TO_MARKER" and bot.r[R_MARKER_CMD] == 0
    # near the marker (< 0.1 m) with a mine visible: COLLECT_OBJECT / MOVE_TO(mine)
    bot.step([(KIND_MARKER, 0.0, 0.05, 5000), (KIND_MINE, 0.0, 0.8, 1000)])
    assert bot.fsa == "MOVE_TO_MINE"
    bot.step([(KIND_MARKER, 0.0, 0.5, 5000), (KIND_MINE, 0.0, 0.3, 1000)])
    assert bot.fsa == "PICKUP" and bot.r[R_MAGNET] == 1 and bot.r[R_V] == 0
    bot.r[R_HOLDING] = 1.0                                   # the world's electromagnet grabbed it
    bot.step([(KIND_MARKER, 0.0, 0.5, 5000)])
    assert bot.fsa == "MOVE_TO_GOAL" and bot.r[R_MAGNET] == 1 and abs(bot.r[R_W]) > 0  # base is behind
    bot.r[0], bot.r[1] = 2.3, 10.0                           # within base_drop_radius of the remembered base
    bot.step()
    assert bot.fsa == "DROP" and bot.r[R_MAGNET] == 0
    bot.r[R_HOLDING] = 0.0
    assert bot.step([(KIND_MARKER, 0.2, 9.0, 5000)]).fsa == "MOVE_TO_MARKER"   # after a drop: marker seen -> go
    bot.r[R_FSA] = fsa.DROP
    assert bot.step().fsa == "EXPLORE"                                      # none -> FIND_OBJECT


def test_forager_removes_an_empty_marker():
    bot = Bot(role=FORAGER)
    bot.step([(KIND_MARKER, 0.0, 4.0, 5003)])
    assert bot.fsa == "MOVE_TO_MARKER"
    bot.step([(KIND_MARKER, 0.0, 0.05, 5003)])
    assert bot.fsa == "EXPLORE" and bot.r[R_MARKER_CMD] == fsa.MARKER_REMOVE and bot.r[R_MARKER_ID] == 5003


def test_forager_without_base_memory_explores_while_holding():
    bot = Bot(role=FORAGER)
    bot.r[R_HOLDING] = 1.0
    bot.step()
    assert bot.fsa == "MOVE_TO_GOAL" and bot.r[R_MAGNET] == 1 and bot.r[R_V] > 0


def test_avoid_obstacles_turns_away_from_an_echo():
    bot = Bot(role=FORAGER)
    bot.r[17], bot.r[18] = 0.0, 100.0       # wander straight ahead for a while
    bot.step(obstacles=[(0.3, 0.15)])       # echo ahead-left, close
    assert bot.r[R_W] < 0


# ---------------------------------------------------------------- policy files
def _policy_doc():
    q = np.arange(48 * 3, dtype=float).reshape(48, 3) / 10 + 1
    return {"format": FORMAT, "roles": list(ROLES), "q": q_to_dict(q), "provenance": {"map": "lab"}}, q


def test_policy_round_trip(tmp_path):
    doc, q = _policy_doc()
    path = tmp_path / "robot1.yaml"
    save_policy(path, q, {"map": "lab", "team_size": 2, "robot_index": 0, "seed": 1})
    q2, prov = load_policy(path)
    np.testing.assert_array_equal(q2[list(FEASIBLE_STATES)], q[list(FEASIBLE_STATES)])
    assert prov["map"] == "lab" and prov["team_size"] == 2 and "code_version" in prov
    data = yaml.safe_load(path.read_text())
    assert list(data) == ["format", "roles", "q", "provenance"] and len(data["q"]) == 27


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(format="roleswitch-policy/0"), "field 'format'"),
    (lambda d: d.update(roles=["SOLDIER", "FORAGER", "MECHANIC"]), "field 'roles'"),
    (lambda d: d["q"].pop("DE1-II0-DD0-ID0/SOLDIER"), "missing state 'DE1-II0-DD0-ID0/SOLDIER'"),
    (lambda d: d["q"].update({"DE0-II1-DD0-ID0/FORAGER": [1, 2, 3]}), "state 'DE0-II1-DD0-ID0/FORAGER': infeasible"),
    (lambda d: d["q"].update({"DE0-II0-DD0-ID0/PILOT": [1, 2, 3]}), "state 'DE0-II0-DD0-ID0/PILOT'"),
    (lambda d: d["q"].update({"DE0-II0-DD0-ID0/FORAGER": [1, 2]}), "state 'DE0-II0-DD0-ID0/FORAGER': expected 3"),
    (lambda d: d["q"].update({"DE1-II1-DD0-ID0/MECHANIC": [1, float("nan"), 3]}), "'DE1-II1-DD0-ID0/MECHANIC'.*finite"),
    (lambda d: d["q"].update({"DE1-II1-DD0-ID0/MECHANIC": [1, "x", 3]}), "'DE1-II1-DD0-ID0/MECHANIC'.*finite"),
    (lambda d: d.update(extra=1), "unknown key 'extra'"),
])
def test_policy_rejections_name_the_file_and_state(mutate, message):
    doc, _ = _policy_doc()
    mutate(doc)
    with pytest.raises(PolicyError, match=message) as e:
        parse_policy(doc, "policies/x.yaml")
    assert "policies/x.yaml" in str(e.value)


def test_policy_save_is_atomic_and_keeps_the_old_file_on_failure(tmp_path):
    _, q = _policy_doc()
    path = tmp_path / "p.yaml"
    save_policy(path, q, {"map": "lab"})
    good = path.read_text()
    bad = q.copy()
    bad[0, 0] = np.inf
    with pytest.raises(ValueError):
        save_policy(path, bad, {"map": "lab"})
    assert path.read_text() == good and [p.name for p in tmp_path.iterdir()] == ["p.yaml"]
    path.write_text("format: [")
    with pytest.raises(PolicyError, match="not valid YAML"):
        load_policy(path)


def test_trigger_bits_match_the_state_encoding():
    p = _p([(KIND_ENEMY, 0.0, 1.0, 1), (KIND_ROBOT_DEAD, 0.0, 10.0, 2)])
    assert trigger_bits_of(p, PA) == 0b1110
    assert state_name(state_index(trigger_bits_of(p, PA), MECHANIC)) == "DE1-II1-DD1-ID0/MECHANIC"


def test_reward_functions_of_table_3_and_the_default():
    assert pm.REWARD_FUNCTIONS == {"R1": (50, 10), "R2": (20, 10), "R3": (20, 20), "R4": (10, 20), "R5": (10, 50)}
    d = pm.RobotParams()
    assert (d.reward_fix, d.reward_mine) == pm.REWARD_FUNCTIONS[pm.DEFAULT_REWARD_FN] == (10.0, 20.0)
    r5 = pm.with_reward_fn(d, "R5")
    assert (r5.reward_fix, r5.reward_mine) == (10.0, 50.0)
    with pytest.raises(ValueError, match="unknown reward function 'R9'"):
        pm.with_reward_fn(d, "R9")


def test_visited_map_cells_wrap_like_a_modulo():
    """past_cell and avoid_past's neighbours wrap without integer division: the same cells."""
    from roleswitch_robot.core.layout import R_TH, R_X, R_Y, VISITED_CELLS
    from roleswitch_robot.core.params import P_PAST_CELL, RobotParams
    from roleswitch_robot.core.schemas import avoid_past, past_cell, wrap_cell
    params = RobotParams().array()
    cell, n = params[P_PAST_CELL], VISITED_CELLS
    for x in np.linspace(-3 * n * cell, 3 * n * cell, 997):
        i, j = past_cell(x, -x, params, n)
        assert (i, j) == (int(math.floor(x / cell)) % n, int(math.floor(-x / cell)) % n)
    for i in range(-n, 2 * n):
        assert wrap_cell(i, n) == i % n
    # the push away from visited cells is the same at an edge cell as in the middle
    rng = np.random.default_rng(1)
    visited = rng.integers(0, 50, (n, n)).astype(np.uint16)
    r = new_robot_row(0.5 * cell, 0.5 * cell, 0.0, FORAGER, 0)       # cell (0, 0): neighbours wrap
    shifted = np.roll(np.roll(visited, 5, axis=0), 7, axis=1)         # the same map, cell (5, 7)
    r2 = new_robot_row(5.5 * cell, 7.5 * cell, 0.0, FORAGER, 0)
    assert avoid_past(r, visited, params) == avoid_past(r2, shifted, params)
    assert r[R_TH] == r2[R_TH] and r[R_X] != r2[R_X] and r[R_Y] != r2[R_Y]


def test_avoid_past_near_a_wall_pushes_into_it_only_when_the_arena_is_unknown():
    """docs/MODEL.md, 'the searching stall': in a corner cell whose inside neighbours are
    visited, the literal sum (cells beyond the walls never visited) pushes the robot into the
    corner; with the arena known those cells count as the robot's own and the push is out,
    towards the less visited inside. In the middle of the arena both rules agree bit for bit."""
    from roleswitch_robot.core.layout import VISITED_CELLS
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.schemas import avoid_past
    n = VISITED_CELLS
    unknown, known = RobotParams().array(), RobotParams(arena_width=60.0, arena_height=45.0).array()
    visited = np.zeros((n, n), np.uint16)
    visited[0, 0], visited[1, 0], visited[0, 1], visited[1, 1] = 400, 30, 30, 10    # pinned in cell (0, 0)
    r = new_robot_row(1.0, 1.0, 0.0, FORAGER, 0)                      # heading +x: robot frame = world frame
    into = avoid_past(r, visited, unknown)
    out = avoid_past(r, visited, known)
    assert into[0] < 0.0 and into[1] < 0.0, into                      # towards x < 0, y < 0: the walls
    assert out[0] > 0.0 and out[1] > 0.0, out                         # back into the arena
    rng = np.random.default_rng(2)
    visited = rng.integers(0, 50, (n, n)).astype(np.uint16)
    for x, y in ((30.0, 22.0), (3.1, 40.9), (57.9, 2.1)):             # every neighbour cell inside
        r = new_robot_row(x, y, 0.4, FORAGER, 0)
        assert avoid_past(r, visited, unknown) == avoid_past(r, visited, known)


def test_the_heading_cache_follows_the_heading():
    from roleswitch_robot.core.layout import R_COS_TH, R_SIN_TH, R_TH
    from roleswitch_robot.core.robot import cache_heading
    r = new_robot_row(1.0, 2.0, 0.3, FORAGER, 0)
    assert cache_heading(r) == (math.cos(0.3), math.sin(0.3))
    r[R_TH] = -2.0                      # a pose update (the world's kinematics, a pose topic)
    assert cache_heading(r) == (math.cos(-2.0), math.sin(-2.0))
    assert (r[R_COS_TH], r[R_SIN_TH]) == (math.cos(-2.0), math.sin(-2.0))


def test_robot_parameters_are_range_checked_by_name():
    import dataclasses

    from roleswitch_robot.core import params as P
    names = {f.name for f in dataclasses.fields(P.RobotParams)}
    ranged = P.POSITIVE | P.NON_NEGATIVE | P.UNIT | P.FLAGS
    assert ranged <= names
    assert names - ranged == {"reward_mine", "reward_fix", "q_init_low", "q_init_high"}   # any finite number
    P.RobotParams().array()                                            # the defaults pass
    for name, bad, says in (("dt", 0.0, "> 0"), ("avoid_gain", -0.1, ">= 0"), ("discount", 1.01, "in [0, 1]"),
                            ("learning", 2.0, "0 or 1"), ("reward_mine", float("inf"), "finite")):
        with pytest.raises(ValueError, match=f"robot parameter {name} must be {re.escape(says)}, got"):
            P.RobotParams().replace(**{name: bad}).array()
    with pytest.raises(ValueError, match="q_init_low"):
        P.RobotParams(q_init_low=3.0, q_init_high=2.0).array()


def test_the_row_views_name_every_slot_and_write_through():
    """core.row: a node reads and writes the core's rows by name; every slot of each layout
    has exactly one name, generated from its constant, and writes land in the array."""
    from roleswitch_robot.core import layout, percept
    from roleswitch_robot.core.row import ParamRow, PerceptRow, RobotRow
    assert sorted(RobotRow._slots.values()) == list(range(layout.N_ROBOT))
    assert sorted(ParamRow._slots.values()) == list(range(pm.N_PARAMS))
    assert sorted(PerceptRow._slots.values()) == list(range(percept.N_PERCEPT))
    assert list(ParamRow._slots) == [f.name for f in dataclasses.fields(pm.RobotParams)]
    r = new_robot_row(1.0, 2.0, 0.5, FORAGER, 0)
    row = RobotRow(r)
    row.fsa, row.ql_exploration_rate = 3, 0.25
    assert (r[R_FSA], r[layout.R_QL_EXPLORATION_RATE], row.x, row.th) == (3.0, 0.25, 1.0, 0.5)
    p = pm.RobotParams().array()
    ParamRow(p).learning = 0.0
    assert p[pm.P_LEARNING] == 0.0 and ParamRow(p).detect_range == 30.0


def test_warm_kernels_loads_every_kernel_the_robot_nodes_call():
    """roleswitch_robot.warm: a node loads its kernels while it starts, not at its first
    blob or echo inside a timed run. In a fresh process, every compiled kernel that a node
    or the ROS helpers import from the core has a loaded signature after warm_kernels()."""
    import subprocess
    import sys
    code = r"""
import ast, importlib, pathlib, sys
import roleswitch_robot
from numba.core.registry import CPUDispatcher
pkg = pathlib.Path(roleswitch_robot.__file__).parent
used = set()
for f in sorted((pkg / "nodes").glob("*.py")) + sorted((pkg / "ros").glob("*.py")):
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("core") and node.level == 2:
            mod = importlib.import_module("roleswitch_robot." + node.module)
            used |= {(node.module, a.name) for a in node.names if isinstance(getattr(mod, a.name, None), CPUDispatcher)}
    tree = ast.parse(f.read_text())
    aliases = {(a.asname or a.name): a.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
               and node.module == "core" and node.level == 2 for a in node.names}
    for node in ast.walk(tree):             # ql.init_q(...) after `from ..core import qlearner as ql`
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            mod = importlib.import_module("roleswitch_robot.core." + aliases[node.value.id])
            if isinstance(getattr(mod, node.attr, None), CPUDispatcher):
                used.add((aliases[node.value.id], node.attr))
from roleswitch_robot.warm import warm_kernels
warm_kernels()
missing = sorted(f"{m}.{n}" for m, n in used
                 if not getattr(importlib.import_module("roleswitch_robot." + (m if m.startswith("core") else "core." + m)), n).signatures)
print(len(used), missing)
sys.exit(1 if missing or len(used) < 15 else 0)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr[-2000:]


_INLINE_PROBE = r'''
import hashlib
import numpy as np
from roleswitch_robot import compile_setup, numba_inliner
from roleswitch_robot.core import jit
from roleswitch_sim.tools.engine_asm import neutral
compile_setup.set_up()

@jit.njit
def leaf(a, i):
    s = 0.0
    for k in range(a.shape[1]):
        if a[i, k] > 0.5:
            s += a[i, k] * 2.0
        else:
            s -= 1.0
    return s

@jit.njit
def mid(a, i):
    t = leaf(a, i)
    if t > 0.0:
        return t + leaf(a, (i + 1) % a.shape[0])
    return t

@jit.njit_once
def top(a, out):
    for i in range(a.shape[0]):
        out[i] = mid(a, i) + leaf(a, i)

a = np.random.default_rng(1).random((5, 7))
out = np.zeros(5)
top(a, out)
asm = neutral(top.inspect_asm(top.signatures[0]))
print(numba_inliner.applied(), out.tolist(), hashlib.sha256(asm.encode()).hexdigest())
'''


def test_numba_inlines_the_same_machine_code_without_its_thrown_away_ir_copies(tmp_path):
    """The compile set-up spares numba's inliner the deep copies of IR it discards (compile time,
    docs/PERFORMANCE.md §5). A chain of inlined helpers (a loop, branches, the same helper
    inlined at three call sites, two levels deep) compiles to the same machine code
    (numba's per-process names made neutral, as tools engine_asm does) and the same numbers as with
    numba's copies, in fresh processes with empty caches."""
    import os
    import subprocess
    import sys
    probe = tmp_path / "inline_probe.py"             # numba caches only functions with a source file
    probe.write_text(_INLINE_PROBE)
    seen = {}
    for copies in ("0", "1"):
        env = dict(os.environ, ROLESWITCH_NUMBA_COPIES=copies, NUMBA_CACHE_DIR=str(tmp_path / copies))
        r = subprocess.run([sys.executable, str(probe)], env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        patched, values, asm = r.stdout.split()[0], r.stdout[r.stdout.index("["):r.stdout.index("]") + 1], \
            r.stdout.split()[-1]
        seen[copies] = (patched, values, asm)
    assert seen["0"][0] == "True" and seen["1"][0] == "False"     # the patch applies to the pinned numba
    assert seen["0"][1:] == seen["1"][1:]
