"""World core: rules of PAPER §2, sensing, determinism, maps (no ROS)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from roleswitch_robot.core import rng as _rng
from roleswitch_robot.core.layout import (
    R_EV_DELIVERED,
    R_EV_FIXED,
    R_EV_REPAIRED,
    R_HOLDING,
    R_MAGNET,
    R_MARKER_CMD,
    R_MARKER_ID,
    R_MARKER_X,
    R_MARKER_Y,
    R_ROLE,
    R_STATUS,
    R_X,
    R_Y,
)
from roleswitch_robot.core.percept import KIND_BASE, KIND_MARKER, KIND_MINE, KIND_ROBOT_DEAD
from roleswitch_robot.core.roles import FORAGER, MECHANIC, SOLDIER
from roleswitch_robot.core.status import KILLED, STUCK
from roleswitch_robot.core.teams import fixed_team, parse_team
from roleswitch_sim.vision.measure.agreement import geometric_blobs
from roleswitch_sim.world import geometry, rules
from roleswitch_sim.world.maps import MAP_NAMES, MAPS_DIR, MapError, load_map, parse_map
from roleswitch_sim.world.run import results, run_to_end
from roleswitch_sim.world.state import Worlds
from roleswitch_sim.world.world_layout import (
    ENEMY_HUNT,
    ENEMY_RETREAT,
    ENEMY_WAIT,
    K_ACTIVE,
    K_X,
    K_Y,
    M_CARRIER,
    M_STATE,
    M_X,
    M_Y,
    MINE_CARRIED,
    MINE_DELIVERED,
    W_DEATHS,
    W_DELIVERED,
    W_DONE,
    W_EN_MODE,
    W_EN_TIMER,
    W_EN_X,
    W_EN_Y,
    W_INTERCEPTS,
    W_KILLS,
    W_MARKERS_PLACED,
    W_MARKERS_REMOVED,
    W_PICKED,
    W_REPAIRS,
    W_RESULT,
    W_STUCK,
    WP_BASE_X,
    WP_BASE_Y,
    WP_DT,
    WP_ENEMY_SPEED,
    WP_HAZARD_MAX_INTERVAL,
    WP_HEIGHT,
    WP_SONAR_RANGE,
    WP_WIDTH,
)

MAP3 = load_map("map3")


def worlds(team="3/1/2", n=1, seed=1, spec=MAP3, **kw) -> Worlds:
    return Worlds(spec, parse_team(team), n, seed, **kw)


def _blob_kinds(w: Worlds, i: int, b: int = 0):
    return [(k, brg, r, int(oid)) for k, brg, r, oid in geometric_blobs(w, b, i)]


def test_every_shipped_map_loads_with_table_1_counts():
    table = {"map1": (21, 4, 1), "map2": (146, 4, 0), "map3": (11, 1, 0), "map4": (21, 1, 1), "map5": (51, 3, 3),
             "map6": (16, 1, 0), "map7": (35, 35, 0)}
    for name in MAP_NAMES:
        m = load_map(name)
        if name in table:
            assert (m.mines_total, len(m.patches), sum(p.marked for p in m.patches)) == table[name], name
    assert len(load_map("map6").obstacles) > 10
    assert {p.mines for p in load_map("map7").patches} == {1}
    lab = load_map("lab")
    assert lab.width == pytest.approx(16 * 0.3048, abs=1e-3) and lab.height == pytest.approx(12 * 0.3048, abs=1e-3) and lab.dead_pole


def test_kill_at_0_1_m():
    for gap, killed in ((0.0999, True), (0.1001, False)):
        w = worlds("0/0/1")
        R, Wb = w.R[0], w.W[0]
        step = w.wp[WP_ENEMY_SPEED] * w.wp[WP_DT]
        R[0, R_X], R[0, R_Y] = 10.0, 10.0
        Wb[W_EN_X], Wb[W_EN_Y], Wb[W_EN_MODE] = 10.0 + gap + step, 10.0, ENEMY_HUNT
        rules.enemy(R, w.M[0], w.wp, Wb, w.E[0], w.S[0])
        assert (R[0, R_STATUS] == KILLED) == killed, gap
        assert (Wb[W_EN_MODE] == ENEMY_RETREAT) == killed and Wb[W_KILLS] == int(killed)
        assert w.events() == ([("KILLED", 0)] if killed else [])


def test_soldier_intercept_relocates_the_enemy_to_the_edge():
    w = worlds("0/1/0")
    R, Wb = w.R[0], w.W[0]
    R[0, R_X], R[0, R_Y] = 20.0, 20.0
    Wb[W_EN_X], Wb[W_EN_Y], Wb[W_EN_MODE] = 20.9, 20.0, ENEMY_HUNT
    rules.enemy(R, w.M[0], w.wp, Wb, w.E[0], w.S[0])
    assert Wb[W_INTERCEPTS] == 1 and Wb[W_EN_MODE] == ENEMY_WAIT and Wb[W_EN_TIMER] == MAP3.enemy_wait
    assert w.events() == [("ENEMY_INTERCEPTED", 0)]
    x, y = Wb[W_EN_X], Wb[W_EN_Y]
    assert min(x, y, w.wp[WP_WIDTH] - x, w.wp[WP_HEIGHT] - y) == pytest.approx(0.0, abs=1e-9)
    assert R[0, R_STATUS] == 0
    # a forager that close does not intercept
    w = worlds("1/0/0")
    w.R[0, 0, R_X], w.R[0, 0, R_Y] = 20.0, 20.0
    w.W[0, W_EN_X], w.W[0, W_EN_Y], w.W[0, W_EN_MODE] = 20.5, 20.0, ENEMY_HUNT
    rules.enemy(w.R[0], w.M[0], w.wp, w.W[0], w.E[0], w.S[0])
    assert w.W[0, W_INTERCEPTS] == 0


def test_hazard_interval_is_respected():
    spec = dataclasses.replace(MAP3, hazard_max_interval=50)
    w = worlds("homogeneous", n=4, spec=spec)
    assert ((w.H >= 1) & (w.H <= 50)).all()
    s = _rng.stream_states(9, [0])
    d = np.array([rules.hazard_delay(s, 0, w.wp) for _ in range(20000)])
    assert d.min() == 1 and d.max() == 50 and abs(d.mean() - 25.5) < 0.5
    # in a run: no robot stays alive longer than the interval after its (re)start
    w.step(50)
    assert (w.R[:, :, R_STATUS] != 0).any(axis=1).all() or (w.W[:, W_REPAIRS] > 0).all()
    assert w.wp[WP_HAZARD_MAX_INTERVAL] == 50


def test_repair_by_contact_with_a_mechanic_only():
    for role, dist, repaired in ((MECHANIC, 0.59, True), (MECHANIC, 0.61, False), (FORAGER, 0.4, False)):
        w = worlds("0/0/2")
        R, H = w.R[0], w.H[0]
        H[:] = 1e9
        R[0, R_STATUS] = STUCK
        R[1, R_ROLE] = role
        R[0, R_X], R[0, R_Y], R[1, R_X], R[1, R_Y] = 10.0, 10.0, 10.0 + dist, 10.0
        rules.hazards(R, w.M[0], H, w.wp, w.W[0], w.E[0])
        rules.repairs(R, H, w.wp, w.W[0], w.E[0], w.S[0])
        assert (R[0, R_STATUS] == 0) == repaired, (role, dist)
        assert R[0, R_EV_REPAIRED] == float(repaired) and R[1, R_EV_FIXED] == float(repaired)
        assert w.W[0, W_REPAIRS] == int(repaired)
        assert sorted(w.events()) == ([("REPAIRED", 0), ("ROBOT_FIXED", 1)] if repaired else [])
        if repaired:
            assert 0 < H[0] <= MAP3.hazard_max_interval


def test_mine_delivery_is_counted_only_at_the_base():
    for x, delivered in ((MAP3.base_x + 1.0, True), (MAP3.base_x + 2.0, False)):
        w = worlds("1/0/0")
        R, M = w.R[0], w.M[0]
        R[0, R_X], R[0, R_Y] = x, MAP3.base_y
        M[0, M_STATE], M[0, M_CARRIER] = MINE_CARRIED, 0
        R[0, R_HOLDING], R[0, R_MAGNET] = 1.0, 0.0
        rules.electromagnets(R, M, w.wp, w.W[0], w.E[0])
        assert (M[0, M_STATE] == MINE_DELIVERED) == delivered
        assert w.W[0, W_DELIVERED] == int(delivered) and R[0, R_EV_DELIVERED] == float(delivered)
        assert R[0, R_HOLDING] == 0 and (M[0, M_X], M[0, M_Y]) == (x, MAP3.base_y)
        assert w.events() == [("MINE_DELIVERED" if delivered else "MINE_DROPPED", 0)]


def test_pickup_and_a_dead_carrier_keeps_its_mine_or_drops_it_by_the_maps_rule():
    assert MAP3.dead_load == "keep"                      # the maps' default (docs/MODEL.md)
    for rule in ("keep", "drop"):
        w = worlds("1/0/0", spec=dataclasses.replace(MAP3, dead_load=rule))
        R, M = w.R[0], w.M[0]
        R[0, R_X], R[0, R_Y] = M[3, M_X] + 0.3, M[3, M_Y]
        R[0, R_MAGNET] = 1.0
        rules.electromagnets(R, M, w.wp, w.W[0], w.E[0])
        assert R[0, R_HOLDING] == 1 and M[3, M_STATE] == MINE_CARRIED
        R[0, R_X] += 5.0
        rules.die(0, KILLED, R, M, w.wp, w.W[0], w.E[0])
        if rule == "drop":
            assert M[3, M_STATE] == 0 and M[3, M_X] == R[0, R_X] and R[0, R_HOLDING] == 0
            assert sorted(w.events()) == [("KILLED", 0), ("MINE_DROPPED", 0), ("MINE_PICKED", 0)]
        else:
            assert M[3, M_STATE] == MINE_CARRIED and R[0, R_HOLDING] == 1
            assert sorted(w.events()) == [("KILLED", 0), ("MINE_PICKED", 0)]


def test_all_dead_scores_one_million():
    w = worlds("homogeneous", n=2)
    w.H[:] = 0.0                        # every robot hits a hazard at the first iteration
    w.step(10)
    assert (w.W[:, W_DONE] == 1).all() and (w.W[:, W_RESULT] == 1_000_000).all()
    assert not any(r["cleared"] for r in results(w))


def test_markers_are_visible_in_range_and_only_while_active():
    w = worlds("1/0/0")
    R, K = w.R[0], w.K[0]
    R[0, R_X], R[0, R_Y] = 5.0, 5.0
    K[0, K_X], K[0, K_Y], K[0, K_ACTIVE] = 5.0 + 29.0, 5.0, 1.0
    K[1, K_X], K[1, K_Y], K[1, K_ACTIVE] = 5.0, 5.0 + 31.0, 1.0
    K[2, K_X], K[2, K_Y], K[2, K_ACTIVE] = 6.0, 6.0, 0.0
    markers = [b for b in _blob_kinds(w, 0) if b[0] == KIND_MARKER]
    assert len(markers) == 1 and markers[0][2] == pytest.approx(29.0) and markers[0][3] == 5000


def test_obstacles_occlude_poles_and_mines():
    spec = dataclasses.replace(MAP3, obstacles=(type(load_map("map6").obstacles[0])(x=20.0, y=10.0, radius=1.0),))
    w = worlds("1/0/0", spec=spec)
    R, M = w.R[0], w.M[0]
    R[0, R_X], R[0, R_Y], R[0, 2] = 18.0, 10.0, 0.0
    M[0, M_X], M[0, M_Y] = 21.5, 10.0          # behind the obstacle, within mine range
    M[1, M_X], M[1, M_Y] = 18.0, 12.0          # in the open
    mines = {b[3] for b in _blob_kinds(w, 0) if b[0] == KIND_MINE}
    assert 1001 in mines and 1000 not in mines
    w.wp[WP_BASE_X], w.wp[WP_BASE_Y] = 25.0, 10.0   # base straight behind the obstacle
    assert KIND_BASE not in {b[0] for b in _blob_kinds(w, 0)}
    w.wp[WP_BASE_Y] = 16.0
    assert KIND_BASE in {b[0] for b in _blob_kinds(w, 0)}


def test_dead_robot_is_seen_as_dead():
    w = worlds("0/0/2")
    w.R[0, 1, R_STATUS] = STUCK
    kinds = {b[3]: b[0] for b in _blob_kinds(w, 0)}
    assert kinds[2] == KIND_ROBOT_DEAD


def _snapshot(w: Worlds, b: int):
    return [a[b].copy() for a in (w.R, w.P, w.Q, w.V, w.M, w.K, w.W, w.H, w.E, w.S)]


def test_one_seed_one_run_bit_for_bit_and_independent_of_batch_size():
    import numba
    spec = load_map("map1")
    a = Worlds(spec, parse_team("qlearn"), 3, seed=11)
    b = Worlds(spec, parse_team("qlearn"), 3, seed=11)
    c = Worlds(spec, parse_team("qlearn"), 1, seed=11, world_ids=[2])
    threads = numba.get_num_threads()
    try:
        for w, n in ((a, threads), (b, 1), (c, threads)):      # b on one thread, a and c on every thread
            numba.set_num_threads(n)
            w.step(3000)
    finally:
        numba.set_num_threads(threads)
    for x, y in zip(_snapshot(a, 2), _snapshot(b, 2)):
        assert np.array_equal(x, y)
    for x, y in zip(_snapshot(a, 2), _snapshot(c, 0)):
        assert np.array_equal(x, y)
    assert not np.array_equal(a.R[0], a.R[1])            # independent streams per world
    d = Worlds(spec, parse_team("qlearn"), 1, seed=12, world_ids=[2])
    d.step(3000)
    assert not np.array_equal(d.R[0], c.R[0])


@pytest.mark.parametrize("team, map_name", [("homogeneous", "map3"), ("homogeneous", "map4"), ("2/2/2", "map4")])
def test_teams_of_six_clear_maps(team, map_name):
    """The scale of the units: most runs clear the map before 300,000 iterations (a fixed
    team has a long tail: once its mechanics are dead nobody repairs the others)."""
    w = Worlds(load_map(map_name), parse_team(team), 8, seed=2026)
    run_to_end(w)
    res = results(w)
    quick = [r for r in res if r["cleared"] and r["iterations"] < 300_000]
    assert len(quick) >= 6, res
    assert all(r["mines_delivered"] == load_map(map_name).mines_total for r in quick)


# ---------------------------------------------------------------- map validation
def _good():
    return yaml.safe_load(open(load_map.__globals__["MAPS_DIR"] / "map3.yaml"))


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(colour="red"), "field 'colour': unknown key"),
    (lambda d: d["arena"].update(depth=3), "field 'arena.depth': unknown key"),
    (lambda d: d["arena"].update(width="wide"), "field 'arena.width': expected a number, got 'wide'"),
    (lambda d: d["arena"].update(width=-5.0), "field 'arena.width': must be > 0, got -5.0"),
    (lambda d: d["patches"][0].update(mines=-3), r"field 'patches\[0\].mines': must be >= 0, got -3"),
    (lambda d: d["patches"][0].update(mines=2.5), r"field 'patches\[0\].mines': expected an integer, got 2.5"),
    (lambda d: d["patches"][0].update(x=100.0), r"field 'patches\[0\]': disk at \(100.0"),
    (lambda d: d["base"].update(x=-1.0), r"field 'base': \(-1.0, 4.0\) is outside"),
    (lambda d: d.update(obstacles=[{"x": 10, "y": 99, "radius": 1}]), r"field 'obstacles\[0\]': \(10.0, 99.0\) is outside"),
    (lambda d: d["hazards"].update(max_interval=0), "field 'hazards.max_interval': must be > 0"),
    (lambda d: d["enemy"].update(kill_radius=True), "field 'enemy.kill_radius': expected a number, got True"),
    (lambda d: d.pop("enemy"), "field 'enemy': missing"),
    (lambda d: d.update(patches=[]), "field 'patches': a map needs at least one patch"),
])
def test_map_validation_errors_name_file_field_and_value(mutate, message):
    d = _good()
    mutate(d)
    with pytest.raises(MapError, match=message) as e:
        parse_map(d, "maps/bad.yaml")
    assert str(e.value).startswith("maps/bad.yaml: ")


def test_map_file_errors(tmp_path):
    with pytest.raises(MapError, match="unknown map 'map9'"):
        load_map("map9")
    p = tmp_path / "m.yaml"
    p.write_text("name: [")
    with pytest.raises(MapError, match=f"{p}: not valid YAML"):
        load_map(p)
    with pytest.raises(MapError, match="cannot read"):
        load_map(tmp_path / "none.yaml")


def test_fixed_team_keeps_roles_for_a_whole_run():
    w = Worlds(MAP3, fixed_team(1, 1, 1), 1, seed=4)
    w.step(5000)
    assert list(w.R[0, :, R_ROLE]) == [FORAGER, SOLDIER, MECHANIC]


def test_top_down_picture_is_a_png_of_the_arena(tmp_path):
    from roleswitch_sim.world.picture import TrailRecorder, draw_world
    w = Worlds(load_map("map6"), parse_team("2/2/2"), 1, seed=3)
    w.R[0, 1, R_STATUS] = STUCK
    tr = TrailRecorder(w)
    for _ in range(5):
        w.step(20)
        tr.sample()
    out = draw_world(w, tmp_path / "sub" / "w.png", trails=tr.trails())
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert tr.trails().shape == (6, 5, 2)
    assert [p.name for p in out.parent.iterdir()] == ["w.png"]


# ---------------------------------------------------------------- events and sonar
def test_events_of_each_iteration_add_up_to_the_world_counters():
    from roleswitch_sim.world.world_layout import EVENT_NAMES
    spec = dataclasses.replace(load_map("map1"), hazard_max_interval=3000, enemy_first_wait=300, enemy_wait=300)
    w = Worlds(spec, parse_team("2/2/2"), 1, seed=5)
    seen = {name: 0 for name in EVENT_NAMES}
    for _ in range(12000):
        w.step(1)
        for name, i in w.events():
            assert 0 <= i < w.N
            seen[name] += 1
    W = w.W[0]
    assert seen["MINE_PICKED"] == W[W_PICKED] > 0
    assert seen["MINE_DELIVERED"] == W[W_DELIVERED] > 0
    assert seen["KILLED"] == W[W_KILLS] and seen["STUCK"] == W[W_STUCK] > 0
    assert seen["KILLED"] + seen["STUCK"] == W[W_DEATHS]
    assert seen["REPAIRED"] == W[W_REPAIRS] == seen["ROBOT_FIXED"] > 0
    assert seen["ENEMY_INTERCEPTED"] == W[W_INTERCEPTS]
    assert seen["MARKER_PLACED"] == W[W_MARKERS_PLACED] and seen["MARKER_REMOVED"] == W[W_MARKERS_REMOVED]
    assert W[W_INTERCEPTS] + W[W_KILLS] > 0


def test_marker_place_and_remove_events():
    w = worlds("1/0/0")
    R, K = w.R[0], w.K[0]
    R[0, R_X], R[0, R_Y] = 10.0, 10.0
    R[0, R_MARKER_CMD], R[0, R_MARKER_X], R[0, R_MARKER_Y] = 1.0, 10.5, 10.0
    rules.markers(R, K, w.wp, w.W[0], w.E[0])
    assert w.events() == [("MARKER_PLACED", 0)] and K[0, K_ACTIVE] == 1.0
    R[0, R_MARKER_CMD], R[0, R_MARKER_ID] = 2.0, -1.0
    rules.markers(R, K, w.wp, w.W[0], w.E[0])
    assert sorted(w.events()) == [("MARKER_PLACED", 0), ("MARKER_REMOVED", 0)] and K[0, K_ACTIVE] == 0.0


def test_sonar_ranges_see_walls_obstacles_and_robots_along_16_pioneer_directions():
    from roleswitch_sim.world.world_layout import SONAR_ANGLES_DEG
    rad = 0.25
    spec = dataclasses.replace(MAP3, obstacles=(type(load_map("map6").obstacles[0])(x=13.0, y=1.25, radius=1.0),))
    w = worlds("0/0/2", spec=spec)
    R = w.R[0]
    R[0, R_X], R[0, R_Y], R[0, 2] = 10.0, 1.25, math.pi / 2    # facing +y, 1 m from the bottom wall
    a10 = math.radians(100.0)                                  # another robot 3 m along the +10 deg sonar
    R[1, R_X], R[1, R_Y] = 10.0 + 3.0 * math.cos(a10), 1.25 + 3.0 * math.sin(a10)
    s = w.sonar(0)[0]
    assert len(SONAR_ANGLES_DEG) == 16 and s.shape == (16,)
    ang = dict(enumerate(SONAR_ANGLES_DEG))
    front = [k for k, a in ang.items() if a == 10.0][0]
    assert s[front] == pytest.approx(3.0 - 2 * rad, abs=1e-9)
    rear = [k for k, a in ang.items() if a == 170.0][0]          # towards the bottom wall
    assert s[rear] == pytest.approx(1.25 / math.cos(math.radians(10)) - rad, abs=1e-9)
    right = [k for k, a in ang.items() if a == -90.0]            # +x: the obstacle 3 m away, 2 m to its surface
    assert all(s[k] == pytest.approx(3.0 - 1.0 - rad, abs=1e-9) for k in right)
    left = [k for k, a in ang.items() if a == 90.0]              # -x: wall 10 m away, beyond the 5 m range
    assert all(s[k] == w.wp[WP_SONAR_RANGE] for k in left)
    assert (s >= 0).all() and (s <= w.wp[WP_SONAR_RANGE]).all()


def test_sonar_driven_robots_still_clear_a_map():
    w = Worlds(MAP3, parse_team("homogeneous"), 1, seed=2026, sonar_percept=True)
    run_to_end(w)
    assert results(w)[0]["cleared"]


def test_a_line_of_sight_tests_only_the_obstacles_that_can_cut_it_with_the_same_answer():
    """far_occluded looks at one axis-sorted slice of the obstacles; it must agree with a
    test against all of them, also for segments grazing an obstacle and leaving the arena."""
    rng = np.random.default_rng(3)
    for map_name in ("map6", "map3"):
        w = Worlds(load_map(map_name), parse_team("homogeneous"), 1, seed=1)
        obs = w.obstacles
        every = geometry.obstacle_rows(obs, np.arange(obs.shape[0]))
        sight, index = geometry.line_of_sight_table(obs, w.wp)
        W, H = w.wp[WP_WIDTH], w.wp[WP_HEIGHT]
        hidden = 0
        for k in range(20000):
            ax, ay = rng.uniform(-2, W + 2), rng.uniform(-2, H + 2)
            if k % 3 == 0 and obs.shape[0]:      # aim at an obstacle's rim: grazing lines of sight
                o = obs[rng.integers(obs.shape[0])]
                a = rng.uniform(0, 2 * np.pi)
                bx, by = o[0] + o[2] * np.cos(a) * (1 + rng.normal(0, 1e-9)), o[1] + o[2] * np.sin(a)
            else:
                bx, by = ax + rng.normal(0, 15), ay + rng.normal(0, 15)
            want = geometry.occluded(ax, ay, bx, by, every, 0, every.shape[1])
            assert geometry.far_occluded(ax, ay, bx, by, sight, index) == want, (map_name, ax, ay, bx, by)
            hidden += want
        assert (hidden > 1000) == (obs.shape[0] > 0), hidden


def test_a_near_table_kept_while_a_robot_moves_little_holds_every_obstacle_near_it():
    """near_table is rebuilt only after NEAR_SLACK of motion; in between it must still hold
    (in obstacle order) every obstacle a fresh near_obstacles() would give."""
    w = Worlds(load_map("map6"), parse_team("homogeneous"), 1, seed=1)
    obs, reach = w.obstacles, geometry.near_reach(w.wp)
    near, near_at = geometry.new_near_tables(1, obs)
    fresh = np.empty((4, obs.shape[0]))
    rng = np.random.default_rng(5)
    x, y, rebuilt = 20.0, 20.0, 0
    for _ in range(3000):
        x, y = x + rng.normal(0, 0.05), y + rng.normal(0, 0.05)
        before = near_at.copy()
        stop = geometry.near_table(0, x, y, obs, reach, near, near_at)
        rebuilt += not np.array_equal(before, near_at, equal_nan=True)
        m = geometry.near_obstacles(x, y, obs, reach, fresh, 0)
        kept = [tuple(c) for c in near[:, :stop].T]
        need = [tuple(c) for c in fresh[:, :m].T]
        assert set(need) <= set(kept) and [c for c in kept if c in need] == need
    assert 10 < rebuilt < 1000, rebuilt


def test_sensing_and_collisions_with_kept_near_tables_match_the_whole_obstacle_table():
    """One world stepped in one call (near tables kept across iterations) and the same world
    stepped one iteration per call (tables rebuilt every time) end in the same state."""
    spec = load_map("map6")
    a = Worlds(spec, parse_team("homogeneous"), 1, seed=4)
    b = Worlds(spec, parse_team("homogeneous"), 1, seed=4)
    a.step(600)
    for _ in range(600):
        b.step(1)
    for x, y in zip(_snapshot(a, 0), _snapshot(b, 0)):
        assert np.array_equal(x, y)


def test_state_hashes_tell_runs_apart_and_repeat():
    runs = []
    for seed in (3, 3, 4):
        w = Worlds(load_map("lab"), parse_team("qlearn"), 2, seed=seed)
        w.step(300)
        runs.append(w.digest())
    assert runs[0] == runs[1] != runs[2]


# ---------------------------------------------------------------- bad input, one line each
def test_a_binary_file_as_a_map_is_refused_by_name(tmp_path):
    p = tmp_path / "photo.yaml"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(MapError, match=r"photo\.yaml: not a UTF-8 text file"):
        load_map(p)


@pytest.mark.parametrize("what", ["base", "start"])
def test_an_obstacle_covering_the_base_or_the_start_is_refused(tmp_path, what):
    doc = yaml.safe_load((MAPS_DIR / "map3.yaml").read_text())
    doc["obstacles"] = [{"x": doc[what]["x"] + 0.3, "y": doc[what]["y"], "radius": 0.5}]
    p = tmp_path / "blocked.yaml"
    p.write_text(yaml.safe_dump(doc))
    with pytest.raises(MapError, match=rf"blocked\.yaml: field 'obstacles\[0\]': .* covers the {what}"):
        load_map(p)


@pytest.mark.parametrize("args, says", [
    (["--worlds", "-2"], "--worlds must be >= 1, got -2"),
    (["--map", "nosuchmap"], "--map: unknown map 'nosuchmap'"),
    (["--team", "7/7"], "--team: unknown team '7/7'"),
    (["--size", "0"], "--size must be >= 1, got 0"),
])
def test_the_world_cli_answers_bad_input_in_one_line(args, says):
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "roleswitch_sim.world.run", *args], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 2 and says in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_phase_profile_times_the_engines_own_functions():
    """The benchmark command's loops and report, run as Python (NUMBA_DISABLE_JIT: its
    compiled loops inline the whole engine, a minute of compiling on a fresh machine for
    a check of the tool, not of the engine), and its argument errors."""
    import os
    import subprocess
    import sys
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    cmd = [sys.executable, "-m", "roleswitch_sim.tools.phase_profile", "--map", "lab"]
    out = subprocess.run([*cmd, "--iterations", "5", "--reps", "3"], capture_output=True, text=True, env=env,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    for phase in ("full iteration", "sense", "decide (robot_step)", "world rules", "world alone"):
        assert phase in out.stdout, out.stdout
    bad = subprocess.run([*cmd, "--reps", "0"], capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "--reps >= 1" in bad.stderr and "Traceback" not in bad.stderr, bad.stderr


# ---------------------------------------------------------------- why a run ended
def test_each_run_records_why_it_ended_its_last_delivery_and_fsa_time():
    from roleswitch_robot.core.fsa import FSA_NAMES
    from roleswitch_robot.core.teams import homogeneous_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run import run_to_end
    from roleswitch_sim.world.state import Worlds
    w = Worlds(load_map("lab"), homogeneous_team(2), 3, seed=4, max_iterations=1500)
    run_to_end(w)
    for b in range(3):
        c, end = w.counters(b), w.end_reason(b)
        assert end in ("cleared", "cap", "all_dead")
        assert (end == "cleared") == c["cleared"]
        if end == "cap":
            assert c["iterations"] == 1500
        if c["mines_delivered"]:
            assert 0 < c["last_delivery"] <= c["iterations"]
        if end == "cleared":
            assert c["last_delivery"] == c["iterations"]          # the last delivery ends the run
        ft = w.fsa_time(b)
        assert ft.shape == (2, len(FSA_NAMES))
        assert np.array_equal(ft.sum(axis=1), w.role_time(b).sum(axis=1))   # every iteration alive, in one state
    w.end_run(0)
    assert w.end_reason(0) == "stopped"


def test_a_team_that_all_dies_ends_as_all_dead_and_kills_and_stuck_are_apart():
    from roleswitch_robot.core.teams import fixed_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run import run_to_end
    from roleswitch_sim.world.state import Worlds
    w = Worlds(load_map("map1"), fixed_team(2, 0, 0), 2, seed=3, max_iterations=400)
    w.H[:, :] = 10          # both robots get stuck at iteration 10: nobody repairs them
    run_to_end(w)
    for b in range(2):
        c = w.counters(b)
        assert w.end_reason(b) == "all_dead" and c["stuck"] == 2 and c["kills"] == 0 and c["deaths"] == 2


def test_the_marker_jam_stalls_under_the_literal_rule_and_clears_with_marker_patience():
    """docs/MODEL.md, 'foragers jam on a marker': map4, 3/1/2, world 1 of seed 1. With only
    the paper's literal rule (near = within 0.1 m; marker_patience 0) the three foragers
    end up side by side around the last marker and deliver nothing more; with the fix (no
    progress for marker_patience iterations within marker_crowd counts as near) the same
    world clears."""
    from roleswitch_robot.core.params import RobotParams
    from roleswitch_robot.core.teams import parse_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run import results, run_to_end
    from roleswitch_sim.world.state import Worlds
    out = {}
    for patience in (0.0, RobotParams().marker_patience):
        w = Worlds(load_map("map4"), parse_team("3/1/2", 6), 1, seed=1, world_ids=[1], max_iterations=12000,
                   params=RobotParams(marker_patience=patience))
        run_to_end(w)
        out[patience] = results(w)[0]
    jam, fixed = out[0.0], out[RobotParams().marker_patience]
    assert jam["end"] == "cap" and jam["mines_delivered"] < 21 and jam["since_last_delivery"] > 5000, jam
    assert all(share.get("MOVE_TO_MARKER", 0.0) > 0.5 for share in jam["fsa_share"][:3]), jam["fsa_share"][:3]
    assert fixed["end"] == "cleared" and fixed["mines_delivered"] == 21, fixed


def test_the_searching_stall_pins_a_lone_forager_in_a_corner_only_when_the_arena_is_unknown():
    """docs/MODEL.md, 'the searching stall', replayed both ways: one forager started by a
    corner of map 2 (no hazards, no enemy), 16 worlds, 60,000 iterations. With the visited
    map blind to the arena (cells beyond the walls count as never visited) some world pins
    its forager in a corner; with the arena known (the map's robot) none does."""
    import dataclasses

    from roleswitch_robot.core.teams import parse_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.state import Worlds
    spec = load_map("map2")
    spec = dataclasses.replace(spec, start_x=1.5, start_y=1.5, hazard_max_interval=10 ** 9,
                               enemy_first_wait=10 ** 8, enemy_wait=10 ** 8)
    share = {}
    known = spec.robot_params()                     # the map's robot knows its arena (the fix)
    assert (known.arena_width, known.arena_height) == (spec.width, spec.height)
    for rule, p in (("blind", known.replace(arena_width=0.0, arena_height=0.0)), ("arena", known)):
        w = Worlds(spec, parse_team("1/0/0", 1), 16, seed=3, params=p, max_iterations=10 ** 7)
        inside = []
        for _ in range(60):
            w.step(1000)
            xy = np.array([w.robot_poses(b)[0, :2] for b in range(w.B)])
            inside.append((np.minimum(xy[:, 0], spec.width - xy[:, 0]) < 2.0)
                          & (np.minimum(xy[:, 1], spec.height - xy[:, 1]) < 2.0))
        share[rule] = np.mean(inside, axis=0)
    assert share["blind"].max() > 0.5, share["blind"]
    assert share["arena"].max() < 0.2, share["arena"]


def test_the_enemy_is_a_parameter_of_the_world_seen_range_and_speed():
    """Worlds.set_enemy (the enemy study): the seen range decides whether a hunting enemy
    15 m away is in a robot's percept; a faster enemy kills more fixed foragers on the same
    worlds; bad values are refused by name."""
    from roleswitch_robot.core.percept import EN_COUNT
    from roleswitch_sim.world.world_layout import W_EN_TIMER
    seen = {}
    for rng_m in (30.0, 10.0):
        w = worlds("homogeneous")
        w.set_enemy(enemy_seen_range=rng_m)
        w.W[0, W_EN_X], w.W[0, W_EN_Y] = w.R[0, 0, R_X] + 15.0, w.R[0, 0, R_Y]
        w.W[0, W_EN_MODE], w.W[0, W_EN_TIMER] = ENEMY_HUNT, 0.0
        w.step(2)
        seen[rng_m] = w.P[0, 0, EN_COUNT]
    assert seen[30.0] == 1.0 and seen[10.0] == 0.0, seen
    kills = {}
    for speed in (0.3, 0.75):
        w = Worlds(load_map("map1"), parse_team("3/1/2", 6), 4, seed=5, max_iterations=40_000)
        w.set_enemy(enemy_speed=speed)
        run_to_end(w)
        kills[speed] = sum(w.counters(b)["kills"] for b in range(4))
    assert kills[0.75] > 2 * max(kills[0.3], 1), kills
    w = worlds()
    with pytest.raises(ValueError, match="enemy_speed must be > 0 m/s, got -1"):
        w.set_enemy(enemy_speed=-1.0)
    with pytest.raises(ValueError, match=r"enemy_seen_range must be in \(0, 30\] m, got 50"):
        w.set_enemy(enemy_seen_range=50.0)


def test_run_trials_is_the_trial_by_trial_training_without_waiting_for_the_batch():
    """world.run.run_trials: each world starts its next trial when its last ends; the
    results, the Q-tables and every state array equal the loop that resets the whole batch
    trial by trial (worlds of very different lengths: map 4, capped short)."""
    from roleswitch_sim.world.run import run_to_end, run_trials
    make = lambda: Worlds(load_map("map4"), parse_team("qlearn", 6), 6, seed=5, max_iterations=9000)  # noqa: E731
    a, b = make(), make()
    loop = [[] for _ in range(a.B)]
    for t in range(4):
        a.reset(trial=t, episode=t + 1)
        run_to_end(a)
        for k in range(a.B):
            loop[k].append(int(a.result[k]))
    lengths = []
    assert run_trials(b, 4, lengths) == loop and len(lengths) == 24
    assert a.digest() == b.digest()
    assert len({tuple(r) for r in loop}) > 1        # the worlds did differ


def test_a_run_digest_is_blake2b_over_each_iterations_state_bytes_and_sees_one_change():
    """RunDigest (world_sim's state_digest, the twin's, Trace.run_digest) written out by hand:
    BLAKE2b-96 over each iteration's BLAKE2b-96 of its state parts' bytes, in order; one
    value of one iteration changed changes it."""
    import hashlib

    from roleswitch_robot.core.teams import homogeneous_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run_trace import PARTS, RunDigest, Trace
    from roleswitch_sim.world.state import Worlds
    w = Worlds(load_map("lab"), homogeneous_team(2), 1, 1)
    trace, live = Trace.new(), RunDigest()
    for _ in range(3):
        w.step(1)
        trace.record(w)
        live.add_world(w)
    outer = hashlib.blake2b(digest_size=12)
    for t in range(3):
        inner = hashlib.blake2b(digest_size=12)
        for part in PARTS:
            inner.update(np.ascontiguousarray(trace.rows[part][t]).tobytes())
        outer.update(inner.digest())
    assert trace.run_digest() == live.hexdigest() == outer.hexdigest()
    trace.rows[PARTS[0]][1] = trace.rows[PARTS[0]][1].copy()
    trace.rows[PARTS[0]][1].flat[0] += 1.0
    assert trace.run_digest() != outer.hexdigest()
