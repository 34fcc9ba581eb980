"""The experiment CLI: tasks, resumable store, fit, role shares, the quick run's
schema, resume, and the Dask path against a LocalCluster on 127.0.0.1."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, RS_RUN
from roleswitch_robot.core.policy import load_policy
from roleswitch_robot.core.roles import FORAGER, MECHANIC, SOLDIER
from roleswitch_robot.core.states import COMMON_STATES, FEASIBLE_STATES, N_STATES
from roleswitch_sim.experiments.protocol import grid, report
from roleswitch_sim.experiments.protocol.policies import role_shares
from roleswitch_sim.experiments.protocol.runner import RunStore, execute, task_hash
from roleswitch_sim.experiments.protocol.task import Task, run_task

REQUIRED = {"experiment": str, "map": str, "team": str, "team_size": int, "reward_fn": (str, type(None)),
            "learning_rate": (float, type(None)), "exploration_rate": (float, type(None)),
            "exploration_decay": (float, type(None)), "seed": int, "trial": int, "iterations": int,
            "cleared": bool, "mines_delivered": int, "deaths": int, "repairs": int, "intercepts": int,
            "world": int, "mode": (str, type(None)), "end": str, "kills": int, "stuck": int,
            "training_curve": (list, type(None)), "wall_s": float}
TEAMS = {"het_3_1_2", "het_2_2_2", "homogeneous", "qlearn", "qlearn_tuned"}


def experiments(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(RS_RUN), "roleswitch_sim", "experiments", *args],
                          capture_output=True, text=True, timeout=timeout)


def tiny(**kw) -> Task:
    base = dict(experiment="teams", map="map3", team="qlearn", team_size=2, seed=7, trials=2, training_trials=1,
                reward_fn="R4", learning_rate=0.1, exploration_rate=0.1, exploration_decay=1.0,
                max_iterations=20_000)
    return Task(**(base | kw))


def without_wall(path) -> list[dict]:
    return [{k: v for k, v in json.loads(line).items() if k != "wall_s"} for line in open(path)]


def test_task_identity_and_streams_are_stable():
    a, b = tiny(), tiny()
    assert a.key() == b.key() and a.stream_seed() == b.stream_seed() and task_hash(a) == task_hash(b)
    assert tiny(seed=8).stream_seed() != a.stream_seed() and tiny(map="map4").stream_seed() != a.stream_seed()
    # paired worlds: the worlds' seed depends on the global seed and the map only
    assert tiny(reward_fn="R1").stream_seed() == a.stream_seed() == tiny(team="het_2_2_2", team_size=6).stream_seed()
    assert task_hash(tiny(reward_fn="R1")) != task_hash(a)
    p = tiny(reward_fn="R1").robot_params()
    assert (p.reward_fix, p.reward_mine) == (50.0, 10.0)
    assert Task(experiment="teams", map="map3", team="het_3_1_2", team_size=6, seed=1, trials=1).make_team().roles.count(FORAGER) == 3
    with pytest.raises(ValueError, match="unknown team 'het3'"):
        Task(experiment="teams", map="map3", team="het3", team_size=6, seed=1, trials=1).make_team()


def test_run_task_is_deterministic_and_reports_every_field():
    r1, r2 = run_task(tiny()), run_task(tiny())
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in r1]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in r2]
    assert [(r["trial"], r["mode"]) for r in r1] == [(0, "learning"), (1, "learning"), (0, "greedy"), (1, "greedy")]
    assert all(len(r["training_curve"]) == 1 for r in r1 if r["mode"] == "learning")
    assert all(len(r["policy"][i]) == len(r["visited"][i]) == 27 for r in r1 if r["mode"] == "greedy" for i in (0, 1))
    for r in r1:
        for k, t in REQUIRED.items():
            assert isinstance(r[k], t), (k, r[k])
        assert 0 < r["iterations"] <= 1_000_000


def test_protocol_grid_contains_table_2_and_the_sizes_it_promises():
    cells = grid.tune_grid(quick=False)
    assert len(cells) == len(set(cells)) == 24 and {c[3] for c in cells} == {0.9, 1.0}   # alpha decay is tuned
    plan = grid.Plan(grid.PAPER_MAPS, 30, 30, 1)
    s1 = grid.tune_tasks(plan, 1)
    for m, paper in grid.PAPER_TUNED.items():      # the paper's cell is always a candidate, on tuning worlds
        mine = [t for t in s1 if t.map == m]
        assert (paper[:3] + (paper[3],)) in {(t.learning_rate, t.exploration_rate, t.exploration_decay,
                                              t.learning_rate_decay) for t in mine}
        assert all(t.first_world >= 100_000 and t.trials == 4 for t in mine)
    s2 = grid.tune_tasks(plan, 2, {"map1": [cells[0]]})
    assert {t.map for t in s2} == set(grid.PAPER_MAPS) and all(t.trials == 12 for t in s2)
    assert len([t for t in s2 if t.map == "map1"]) == 2
    assert len(grid.teams_tasks(plan)) == 7 * 4 and all(t.trials == 30 for t in grid.teams_tasks(plan))
    sweep = grid.sweep_tasks(plan)
    assert {t.team_size for t in sweep} == {2, 4, 6, 8, 10, 12, 16, 24, 32, 48}
    assert {t.team_size for t in sweep if t.reward_fn == "R4"} >= set(grid.TEAM_SIZES)
    enemy = grid.enemy_tasks(plan)
    assert {(t.enemy_speed, t.enemy_seen_range) for t in enemy} == {(s, r) for s in (0.3, 0.5, 0.75) for r in (10.0, 30.0)}
    curves = grid.curves_tasks(plan)
    assert len(curves) == 7 and all(t.training_trials == 60 and t.trials == 30 for t in curves)
    pol = grid.policy_tasks(plan, ("lab",))
    assert [(t.trials, t.training_trials > 0) for t in pol] == [(50, False), (50, True)]
    assert {t.team_size for t in pol} == {2}
    assert {t.team_size for t in grid.policy_tasks(plan, ("lab",), "camera_ideal", 4)} == {4}
    tuned = grid.tuned_tasks(plan, {"map1": (0.1, 0.2, 0.99, 1.0)})
    assert {(t.map, t.tag) for t in tuned if t.team == "qlearn_tuned"} >= {("map1", "ours"), ("map1", "paper")}


def test_every_team_meets_the_same_worlds():
    """A world's mines and hazard intervals depend on (seed, map, world, episode) only:
    not on the team, its size, its parameters or the trials it trained before."""
    from roleswitch_robot.core.teams import parse_team
    from roleswitch_sim.world.maps import load_map
    from roleswitch_sim.world.run import run_to_end
    from roleswitch_sim.world.state import Worlds
    spec = load_map("map1")
    a = Worlds(spec, parse_team("homogeneous", 6), 3, seed=11, world_ids=[4, 5, 6])
    b = Worlds(spec, parse_team("3/1/2", 6), 3, seed=11, world_ids=[4, 5, 6])
    c = Worlds(spec, parse_team("qlearn", 6), 3, seed=11, world_ids=[4, 5, 6], max_iterations=3000)
    for t in range(2):                        # c trains two trials first, in other episodes
        c.reset(trial=t, episode=t + 1)
        run_to_end(c)
    c.reset(trial=2, episode=0)
    assert np.array_equal(a.M, b.M) and np.array_equal(a.M, c.M) and np.array_equal(a.H, b.H)
    assert np.array_equal(a.H, c.H) and np.array_equal(a.S[:, 0], c.S[:, 0])
    d = Worlds(spec, parse_team("homogeneous", 12), 3, seed=11, world_ids=[4, 5, 6])   # a bigger team
    assert np.array_equal(a.M, d.M) and np.array_equal(a.H, d.H[:, :6])
    c.reset(trial=3, episode=1)                # another episode is another world
    assert not np.array_equal(a.M, c.M)
    e = Worlds(spec, parse_team("homogeneous", 6), 3, seed=12, world_ids=[4, 5, 6])
    assert not np.array_equal(a.M, e.M)
    # and through tasks: two teams' evaluation rows of one seed and map meet the same worlds
    t1, t2 = tiny(team="het_3_1_2", team_size=6, training_trials=0), tiny(team="homogeneous", team_size=6)
    w1, w2 = run_task(t1, return_worlds=True)[1], run_task(t2, return_worlds=True)[1]
    assert np.array_equal(w1.world_ids, w2.world_ids)


def test_curve_fit_recovers_the_papers_curve():
    xs = np.array([2, 4, 6, 8, 10, 12], dtype=float)
    fit = report.fit_curve(xs, report.paper_curve(xs))
    assert fit["M"] == pytest.approx(-0.16, abs=0.01)
    assert fit["K"] == pytest.approx(10091, rel=0.1) and fit["C"] == pytest.approx(99.6, rel=0.2)
    assert fit["r2_log"] > 0.999
    assert report.paper_curve(2) == pytest.approx(875_000, rel=0.01) and report.paper_curve(12) == pytest.approx(
        91_000, rel=0.02)


def test_role_shares_count_greedy_roles_over_the_feasible_and_common_states():
    q = np.zeros((N_STATES, 3))
    q[:, SOLDIER] = 1.0
    q[list(COMMON_STATES)[:3], FORAGER] = 2.0
    s_all, s_common = role_shares(q, FEASIBLE_STATES), role_shares(q, COMMON_STATES)
    assert s_common["FORAGER"] == pytest.approx(100 * 3 / 12) and s_all["FORAGER"] == pytest.approx(100 * 3 / 27)
    assert s_all["SOLDIER"] == pytest.approx(100 * 24 / 27) and s_all["MECHANIC"] == 0.0
    assert q[0, MECHANIC] == 0.0


def test_store_resumes_and_drops_a_torn_line(tmp_path):
    store = RunStore(tmp_path)
    t1, t2 = tiny(), tiny(map="map4")
    execute([t1], store, workers=1)
    assert store.done(t1) and not store.done(t2)
    with open(store.path, "a") as f:
        f.write('{"experiment": "teams", "map"')        # a write cut by a kill
    again = RunStore(tmp_path)
    assert again.done(t1) and len(again.rows) == 4          # two worlds, learning + greedy
    assert execute([t1], again, workers=1) == 0          # nothing redone
    again.canonicalise()
    assert len(open(store.path).read().splitlines()) == 4
    execute([t2], again, workers=1)                      # keep_only: the rows of the planned tasks stay
    assert again.keep_only({task_hash(t2)}) == 4 and not again.done(t1) and again.done(t2)
    again.canonicalise()
    kept = RunStore(tmp_path)
    assert len(kept.rows) == 4 and kept.done(t2) and not kept.done(t1)


def test_a_stage_reuses_the_worlds_an_earlier_stage_ran_and_they_are_the_same_runs(tmp_path, monkeypatch):
    """Tuning's stage 2 holds stage 1's worlds first: they are taken from stage 1's rows, not
    run again, and the rows equal those of the whole stage run from nothing (a world's
    streams are keyed by seed and world id, not by its batch)."""
    from roleswitch_sim.experiments.protocol import runner
    first = tiny(experiment="tune", trials=2, first_world=100_000, tag="stage1")
    second = tiny(experiment="tune", trials=4, first_world=100_000, tag="stage2")
    other = tiny(experiment="tune", trials=4, first_world=100_000, tag="stage2", learning_rate=0.3)
    store = RunStore(tmp_path / "staged")
    execute([first], store, workers=1)
    ran = []
    monkeypatch.setattr(runner, "run_task", lambda t: ran.append(t) or run_task(t))
    execute([second, other], store, workers=1, earlier=[first])
    assert sorted((t.learning_rate, t.first_world, t.trials) for t in ran) == [(0.1, 100_002, 2), (0.3, 100_000, 4)]
    fresh = RunStore(tmp_path / "fresh")
    execute([second], fresh, workers=1)

    def runs(rows):
        return sorted((r["trial"], r["world"], r["mode"], json.dumps({k: v for k, v in r.items() if k != "wall_s"}))
                      for r in rows)
    assert len(store.rows_of(second)) == 8 and runs(store.rows_of(second)) == runs(fresh.rows_of(second))
    assert [r["wall_s"] for r in store.rows_of(second) if r["world"] < 100_002] == [0.0] * 4
    assert len({r["iterations"] for r in fresh.rows_of(second) if r["mode"] == "greedy"}) > 1   # four worlds, not one
    assert execute([second], RunStore(tmp_path / "staged"), workers=1, earlier=[first]) == 0   # resumed: done


def test_the_cost_table_sums_wall_times_by_stage_and_map_and_counts_repeated_worlds():
    def row(tag, m, world, wall, mode="greedy", lr=0.1):
        return {"experiment": "tune", "map": m, "team": "qlearn", "team_size": 6, "reward_fn": "R4",
                "learning_rate": lr, "exploration_rate": 0.1, "exploration_decay": 1.0, "learning_rate_decay": 1.0,
                "enemy_speed": None, "enemy_seen_range": None, "tag": tag, "mode": mode, "training_trials": 30,
                "seed": 1, "world": world, "wall_s": wall}
    rows = [row("stage1", "map2", 100_000, 120.0), row("stage1", "map2", 100_000, 999.0, mode="learning"),
            row("stage1", "map3", 100_000, 60.0), row("stage2", "map2", 100_000, 30.0),     # the same run again
            row("stage2", "map2", 100_001, 90.0), row("stage2", "map2", 100_000, 0.0, lr=0.3),
            row("stage3", "map2", 100_000, 0.0)]                                             # reused: no wall
    assert report.repeated_tuning_worlds(rows) == (1, 30.0)
    table = report.cost_by_map_markdown(rows)
    assert table[0] == "| experiment | map2 | map3 | all | share |"
    assert table[2] == "| tune stage1 | 2 (1) | 1 (1) | 3 | 60 % |"       # 120 s and 60 s of 300
    assert table[3] == "| tune stage2 | 2 (3) | — | 2 | 40 % |"
    assert table[-3] == "| all | 4 | 1 | 5 | 100 % |" and table[-1].endswith("by a later stage: 1, 0 core-minutes.")


def test_bad_flags_give_clear_errors(tmp_path):
    r = experiments("teams", "--maps", "1,9", "--out", str(tmp_path), timeout=120)
    assert r.returncode != 0 and "unknown map 'map9'" in r.stderr
    r = experiments("teams", "--worlds", "0", "--out", str(tmp_path), timeout=120)
    assert r.returncode == 2 and "--worlds must be >= 1, got 0" in r.stderr
    assert not (tmp_path / "runs.jsonl").exists()


def _tutorials_quick_command() -> list[str]:
    """The arguments of docs/TUTORIAL.md's `experiments all --quick` line, as a reader types them."""
    line = next(x for x in (ROOT / "docs" / "TUTORIAL.md").read_text().splitlines()
                if x.startswith("rs_run roleswitch_sim experiments all --quick"))
    return line.split("#")[0].split()[3:]


def test_all_quick_outputs_pass_the_schema_and_resume(tmp_path):
    """The tutorial's quick command, run as written (its --out moved to a scratch folder)."""
    out = tmp_path / "q"
    args = _tutorials_quick_command()
    assert args[:2] == ["all", "--quick"] and "--out" in args
    args[args.index("--out") + 1] = str(out)
    r = experiments(*args, "--workers", "2")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    rows = [json.loads(line) for line in open(out / "runs.jsonl")]
    assert {r["experiment"] for r in rows} == {"teams", "tune", "tuned", "sweep", "enemy", "curves", "policy"}
    for row in rows:
        for k, t in REQUIRED.items():
            assert isinstance(row[k], t), (k, row)
        assert row["team"] in TEAMS and row["map"] in ("map3", "map4", "lab")
        assert (row["reward_fn"] is None) == (row["team"] not in ("qlearn", "qlearn_tuned"))
        assert row["iterations"] == 1_000_000 or row["iterations"] <= 200_000 or not row["cleared"]
    with open(out / "summary.csv") as f:
        summary = list(csv.DictReader(f))
    assert {s["experiment"] for s in summary} == {"teams", "tune", "tuned", "sweep", "enemy", "curves", "policy"}
    for png in ("fig5_teams.png", "fig6_tuned.png", "fig7_sweep.png", "forest.png", "curves.png", "enemy.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    best = json.loads((out / "tune_best.json").read_text())
    assert set(best) == {"map3", "map4"}
    for name in ("lab_robot1.yaml", "lab_robot2.yaml", "map3_robot1.yaml", "map3_robot2.yaml"):
        q, prov = load_policy(out / "policies" / name)
        assert prov["team_size"] == 2 and math.isfinite(q.sum())
    assert "paper" in (out / "policy_shares.txt").read_text()
    _, prov = load_policy(out / "policies" / "lab_robot1.yaml")     # the evidence travels with the policy
    assert prov["trainings"] == 4 and prov["random_tables"] == 4 and 0 <= prov["trainings_specialised"] <= 4
    assert len(prov["greedy_role_shares"]) == 2 and len(prov["visited_states"]) == 2


def test_dask_local_cluster_gives_the_same_runs_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    args = ["teams", "--quick", "--maps", "map3", "--trials", "2", "--training-trials", "1"]
    r = experiments(*args, "--out", str(tmp_path / "pool"), "--workers", "2")
    assert r.returncode == 0, r.stderr[-3000:]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        r = experiments(*args, "--out", str(tmp_path / "dask"), "--scheduler", cluster.scheduler_address)
        assert r.returncode == 0, r.stderr[-3000:]
    assert without_wall(tmp_path / "pool" / "runs.jsonl") == without_wall(tmp_path / "dask" / "runs.jsonl")
    assert len(without_wall(tmp_path / "dask" / "runs.jsonl")) == 3 * 2 + 2 * 2    # Q-learning: learning + greedy


def _children(pid: int) -> set[int]:
    try:
        return {int(c) for c in open(f"/proc/{pid}/task/{pid}/children").read().split()}
    except OSError:
        return set()


def test_a_stopped_pool_ends_its_workers_mid_task():
    """LocalPool.stop ends a worker busy with a long task within seconds (shutdown alone
    would leave it computing for the task's whole length)."""
    import os
    import time

    from roleswitch_sim.experiments.protocol.pool import LocalPool
    pool = LocalPool(1)
    worker = pool.submit(os.getpid).result(timeout=60)
    try:
        pool.submit(time.sleep, 120)
        time.sleep(0.5)
        pool.stop()
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and _alive(worker):
            time.sleep(0.1)
        assert not _alive(worker), "the worker kept running after stop()"
    finally:
        if _alive(worker):
            os.kill(worker, 9)


def _alive(pid: int) -> bool:
    """A running process (not a zombie waiting to be reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.parametrize("how", ["SIGKILL", "SIGINT"])
def test_pool_workers_end_when_experiments_is_killed_or_interrupted(tmp_path, how):
    """kill -9: the workers see their parent gone; Ctrl-C of the parent alone (the workers
    keep computing unless told): it stops its pool, and exits 130."""
    import os
    import signal
    import time
    parent = subprocess.Popen([sys.executable, str(RS_RUN), "roleswitch_sim", "experiments", "sweep", "--maps", "2",
                               "--trials", "3", "--workers", "2", "--out", str(tmp_path / "out")],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    workers: set[int] = set()
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and len(workers) < 2:     # rs-run execs python: its children
            workers = {c for c in _children(parent.pid)
                       if "spawn_main" in open(f"/proc/{c}/cmdline").read().replace("\0", " ")}
            time.sleep(0.2)
        assert len(workers) >= 2, "the pool never started"
        os.kill(parent.pid, getattr(signal, how))
        code = parent.wait(30)
        assert code == (-signal.SIGKILL if how == "SIGKILL" else 130)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(os.path.exists(f"/proc/{w}") for w in workers):
            time.sleep(0.2)
        alive = [w for w in workers if os.path.exists(f"/proc/{w}")]
        assert not alive, f"orphaned workers {alive}"
    finally:
        for w in workers:           # whatever is left of what this test started
            try:
                os.kill(w, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_resuming_after_an_engine_change_reruns_instead_of_mixing(tmp_path, monkeypatch):
    from roleswitch_sim.experiments.provenance import version
    t = Task(experiment="teams", map="map3", team="homogeneous", team_size=2, seed=1, trials=2, max_iterations=300)
    store = RunStore(tmp_path)
    rows = run_task(t)
    store.add(t, rows)
    assert store.rows[0]["engine_version"] == version.engine_version("map3") and len(store.rows[0]["engine_version"]) == 12
    assert RunStore(tmp_path).done(t)
    seed = t.stream_seed()
    monkeypatch.setattr(version, "_memo", {})
    monkeypatch.setattr(version, "probe", lambda map_name, choice=None: "0123456789ab")   # as if map3's behaviour changed
    monkeypatch.setenv("ROLESWITCH_CACHE_DIR", str(tmp_path / "cache"))
    assert not RunStore(tmp_path).done(t) and t.stream_seed() == seed    # rerun, on the same worlds


def test_the_engine_version_is_the_behaviour_of_a_map_not_the_text(tmp_path, monkeypatch):
    """experiments.version: the version is a digest of the probe's runs on that map, cached
    per source hash; the probe repeats bit for bit, tells maps apart and moves with a rule
    (here: the visited map's arena, the searching-stall fix)."""
    import dataclasses

    from roleswitch_sim.experiments.protocol import task as task_mod
    from roleswitch_sim.experiments.provenance import version
    monkeypatch.setenv("ROLESWITCH_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(version, "_memo", {})
    a = version.engine_version("map4")
    assert a == version.probe("map4") and len(a) == 12 and a != version.probe("map3")
    cache = json.loads((tmp_path / "engine_versions.json").read_text())
    assert cache == {f"{version.source_hash()}|map4": a}
    with monkeypatch.context() as m:
        calls = []
        m.setattr(version, "probe", lambda name: calls.append(name) or "x")
        m.setattr(version, "_memo", {})
        assert version.engine_version("map4") == a and calls == []        # from the cache, no probe
    real = task_mod.Task.robot_params
    monkeypatch.setattr(task_mod.Task, "robot_params",
                        lambda self: dataclasses.replace(real(self), arena_width=0.0, arena_height=0.0))
    assert version.probe("map4") != a


def test_the_vision_version_is_what_the_camera_path_renders_and_detects(tmp_path, monkeypatch):
    """experiments.version.vision_version: a digest of rendered images and detected blobs,
    cached per source; it repeats, and moves when the renderer or the detector does."""
    from roleswitch_robot.vision import detector
    from roleswitch_sim.experiments.provenance import version
    from roleswitch_sim.vision import render
    monkeypatch.setenv("ROLESWITCH_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(version, "_memo", {})
    a = version.vision_probe(samples=3)
    assert a == version.vision_probe(samples=3) and len(a) == 12
    assert version.vision_probe(samples=3, model="real_camera") != a       # another camera, other images
    with monkeypatch.context() as m:
        poles = render.world_poles
        m.setattr(render, "world_poles", lambda w, b, i: poles(w, b, i)[1:])     # the base pole not drawn
        assert version.vision_probe(samples=3) != a
    with monkeypatch.context() as m:
        real = detector.BarcodeDetector.detect
        m.setattr(detector.BarcodeDetector, "detect", lambda self, img, cam: real(self, img, cam)[1:])
        assert version.vision_probe(samples=3) != a
    lab, map1, both = (version.vision_probe(samples=10, maps=m) for m in (("lab",), ("map1",), ("lab", "map1")))
    with monkeypatch.context() as m:       # a change to far poles only: no lab pole is 8 m away (6.1 m diagonal)
        real = detector.BarcodeDetector.detect
        m.setattr(detector.BarcodeDetector, "detect", lambda self, img, cam: [d for d in real(self, img, cam) if d.range < 8.0])
        assert version.vision_probe(samples=10, maps=("lab",)) == lab
        assert version.vision_probe(samples=10, maps=("map1",)) != map1
        assert version.vision_probe(samples=10) != both
    with monkeypatch.context() as m:
        m.setattr(version, "vision_probe", lambda model, maps: "v1" + model + "+".join(maps))
        m.setattr(version, "_aliases", lambda: {})
        assert version.vision_version("ideal") == "v1ideallab+map1"
        assert version.vision_version("ideal", "lab") == "v1ideallab"          # the lab's scenes alone
        m.setattr(version, "_memo", {})
        m.setattr(version, "vision_probe", lambda model, maps: "v2" + model + "+".join(maps))
        assert version.vision_version("ideal") == "v1ideallab+map1"          # from the cache, not probed again
        assert version.vision_version("real_camera") == "v2real_cameralab+map1"
        with pytest.raises(ValueError, match="unknown camera 'fisheye'"):
            version.vision_version("fisheye")
        with pytest.raises(ValueError, match="no vision probe of map 'map7'"):
            version.vision_version("ideal", "map7")


def test_an_older_trees_name_for_both_cameras_names_each_camera_it_still_describes(monkeypatch):
    """experiments.version.camera_names: a name that an older tree gave both cameras at once
    is today's name of a camera whose probe it recorded as today's, and of no other."""
    from roleswitch_sim.experiments.provenance import version
    aliases = {"vision": {"old0both": {"ideal": "i1", "real_camera": "r1"}, "old1both": {"ideal": "i1", "real_camera": "r0"}}}
    monkeypatch.setattr(version, "_aliases", lambda: aliases)
    assert version.camera_names("vision", "ideal", "i1") == ["old0both", "old1both", "i1"]
    assert version.camera_name("vision", "ideal", "i1") == "old0both"
    assert version.camera_names("vision", "real_camera", "r2") == ["r2"]         # it moved: its own name
    assert version.camera_names("sensor", "ideal", "i1") == ["i1"]
    monkeypatch.setattr(version, "_raw", lambda kind, model: {"ideal": "i1", "real_camera": "r2"}[model])
    assert version.same_camera("vision", "ideal", "old1both") and version.same_camera("vision", "ideal", "i1")
    assert not version.same_camera("vision", "real_camera", "old0both")
    assert not version.same_camera("vision", "ideal", None)


def test_migrate_relabels_only_rows_it_can_rebuild_on_maps_whose_behaviour_did_not_change():
    """experiments.migrate: a row group is rebuilt into its task and checked against the
    hash it was stored under (key + old version); rows of a map whose probe differs, or
    whose task cannot be rebuilt, stay as they are."""
    import hashlib

    from roleswitch_sim.experiments.provenance import migrate
    from roleswitch_sim.experiments.provenance.version import engine_version
    t = Task(experiment="teams", map="map3", team="homogeneous", team_size=2, seed=1, trials=2, max_iterations=300)
    rows = run_task(t)
    old = "0123456789ab"
    stored = hashlib.sha256((t.key() + "|" + old).encode()).hexdigest()[:16]
    rows = [dict(r, engine_version=old, task=stored) for r in rows]
    assert migrate.rebuild(rows, stored, old) is None          # its cap (300) is not one a row can say
    t = Task(experiment="teams", map="map3", team="homogeneous", team_size=2, seed=1, trials=2, max_iterations=10_000)
    rows = run_task(t)
    stored = hashlib.sha256((t.key() + "|" + old).encode()).hexdigest()[:16]
    rows = [dict(r, engine_version=old, task=stored) for r in rows]
    assert migrate.rebuild(rows, stored, old) == t
    out, counts = migrate.migrate(rows, {"map3": True})
    assert counts["relabelled"] == 2 and all(r["engine_version"] == engine_version("map3") for r in out)
    assert _stored_under(out, t)
    out, counts = migrate.migrate(rows, {"map3": False})
    assert counts == {"relabelled": 0, "other_behaviour": 2, "not_rebuilt": 0, "current": 0} and out == rows
    tampered = [dict(r, task="ffffffffffffffff") for r in rows]
    out, counts = migrate.migrate(tampered, {"map3": True})
    assert counts["not_rebuilt"] == 2 and out == tampered


def _stored_under(rows, task) -> bool:
    from roleswitch_sim.experiments.protocol.runner import task_hash
    return all(r["task"] == task_hash(task) for r in rows)


def test_the_committed_results_are_of_todays_engine():
    """Every row in docs/results carries the behaviour version of today's engine on its map
    (experiments.version), under the open choice its folder names (sensitivity/NAME=VALUE):
    a change that moves the engine's behaviour fails here until the results it moves are
    regenerated (or, if it moved nothing, this passes untouched)."""
    from roleswitch_sim.experiments.protocol import choices
    from roleswitch_sim.experiments.provenance.version import engine_versions

    def choice_of(f):
        """The choice that a folder of the path names (sensitivity/NAME=VALUE, NAME=VALUE/transfer)."""
        for part in f.relative_to(results).parts[:-1]:
            try:
                return choices.parse(part)
            except ValueError:             # ours, or no choice at all
                continue
        return None
    results = ROOT / "docs" / "results"
    rows = [(f, choice_of(f), json.loads(line))
            for f in sorted((ROOT / "docs" / "results").rglob("runs.jsonl")) for line in f.read_text().splitlines()]
    today = engine_versions([(r.get("map", "lab"), alt) for _, alt, r in rows], workers=2)
    stale = {}
    for f, alt, r in rows:
        m = r.get("map", "lab")
        if r["engine_version"] != today[(m, alt)]:
            stale.setdefault(f"{f.relative_to(ROOT)} {m}", r["engine_version"])
    assert not stale, stale


def test_the_committed_camera_rows_are_of_todays_vision():
    """The camera conditions' rows that docs/results' transfer tables use (the last of each
    condition and seed) carry today's vision version (experiments.version.vision_version)."""
    from roleswitch_sim.experiments.graph.transfer import CAMERA_CONDITIONS, ROW_VISION, SENSOR_CONDITIONS, camera_of
    from roleswitch_sim.experiments.provenance.version import same_camera
    files = sorted((ROOT / "docs" / "results").glob("transfer*/runs.jsonl"))
    assert files
    for f in files:
        last = {}
        for line in f.read_text().splitlines():
            r = json.loads(line)
            last[(r["condition"], r["seed"])] = r
        stale = {k for k, r in last.items() if k[0] in CAMERA_CONDITIONS and
                 not same_camera(ROW_VISION, camera_of(k[0]), r.get("vision_version"))}
        stale |= {k for k, r in last.items() if k[0] in SENSOR_CONDITIONS and
                  not same_camera("sensor", camera_of(k[0]), r.get("sensor_version"))}
        assert not stale, f"{f.relative_to(ROOT)}: {sorted(stale)[:5]}"


# stages of the protocol, in order; a module may import its own stage's and earlier ones
EXPERIMENT_STAGES = (("helpers", {"stats", "run_row", "choices", "pool"}),
                     ("run", {"task", "version", "grid", "runner", "migrate"}),
                     ("select", {"cell_comparisons", "tune_selection", "policies"}),
                     ("claims", {"claims"}),
                     ("report", {"report", "plots"}))


def _experiment_imports(path) -> set[str]:
    import ast
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level in (1, 2):
            # `.task`, `..provenance.version`: the module's own name (they are unique in experiments/)
            names = node.module.split(".") if node.module else []
            if node.level == 2 and len(names) == 1:      # from ..provenance import version
                out |= {a.name for a in node.names}
            elif names:
                out.add(names[-1] if node.level == 2 else names[0])
            else:
                out |= {a.name for a in node.names}
    return out


def test_the_experiments_flow_one_way():
    """The pipeline: run (grid -> tasks -> rows) -> select -> claims -> report; no module
    of an earlier stage imports a later one (entry points such as `command` may import all)."""
    folder = ROOT / "ros_ws" / "src" / "roleswitch_sim" / "roleswitch_sim" / "experiments"
    path_of = {p.stem: p for p in folder.glob("*/*.py")}
    stage_of = {m: k for k, (_, mods) in enumerate(EXPERIMENT_STAGES) for m in mods}
    assert set(stage_of) <= set(path_of), set(stage_of) - set(path_of)
    backwards = []
    for name, k in stage_of.items():
        for dep in _experiment_imports(path_of[name]):
            if stage_of.get(dep, len(EXPERIMENT_STAGES)) > k:
                backwards.append(f"{name} ({EXPERIMENT_STAGES[k][0]}) imports {dep}")
    assert not backwards, backwards


def test_a_row_has_the_fields_of_row_in_their_order():
    from roleswitch_sim.experiments.protocol.run_row import ROW_FIELDS
    rows = run_task(Task(experiment="teams", map="map3", team="qlearn", team_size=2, seed=1, trials=1, training_trials=1, max_iterations=300))
    assert [list(r) for r in rows] == [list(ROW_FIELDS), list(ROW_FIELDS) + ["policy", "visited"]]


def test_an_open_choice_changes_the_world_and_the_engine_version_and_reaches_the_workers(tmp_path, monkeypatch):
    """experiments.choices: a written alternative, a field of the task, changes the maps'
    specs / robots it names (never the lab's own robot), only written values are taken,
    the behaviour version keys on it (rows never mix with ours, the task key does not
    move) and a pool worker, given the task, runs the same choice."""
    import dataclasses

    from roleswitch_sim.experiments.protocol import choices, runner
    from roleswitch_sim.experiments.provenance import version
    from roleswitch_sim.world.maps import load_map
    monkeypatch.setenv("ROLESWITCH_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(version, "_memo", {})
    t = Task(experiment="teams", map="map4", team="het_3_1_2", team_size=6, seed=1, trials=2, max_iterations=10_000)
    ours = (t.robot_params(), version.engine_version("map4"), run_task(t))
    wide = dataclasses.replace(t, choice=("intercept_radius", 3.0))
    assert choices.spec_of(load_map("map4"), wide.choice).intercept_radius == 3.0
    assert choices.spec_of(load_map("lab"), wide.choice).intercept_radius == load_map("lab").intercept_radius
    assert choices.spec_of(load_map("map4"), None) == load_map("map4")
    assert version.engine_version("map4", wide.choice) != ours[1]
    assert wide.key() == t.key() and runner.task_hash(wide) != runner.task_hash(t)
    far = dataclasses.replace(t, choice=("mine_range", 6.0))
    assert far.robot_params().mine_range == 6.0 and t.robot_params() == ours[0]
    assert choices.spec_of(load_map("map4"), far.choice).mine_sense_range == 6.0
    in_worker = runner._single_threaded_run(wide)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]   # noqa: E731
    assert strip(run_task(wide)) == strip(in_worker)
    assert [r["iterations"] for r in in_worker] != [r["iterations"] for r in ours[2]] or \
        [r["intercepts"] for r in in_worker] != [r["intercepts"] for r in ours[2]]
    with pytest.raises(ValueError, match="neither ours"):
        dataclasses.replace(t, choice=("mine_range", 4.0))


def test_the_second_stage_power_estimate_matches_a_hand_computed_case():
    """second_stage.power: n = ((z + 0.84) sd / |log(ratio / threshold)|)^2 from the paired
    log ratios; here every world's ratio is 1.5 or 1.2 (sd of the logs known) against 1.25."""
    import math

    from roleswitch_sim.experiments.protocol import second_stage
    rows = []
    for w in range(30):
        a = 1500 if w % 2 else 1200
        rows += [{"experiment": "teams", "map": "map4", "team": "het_3_1_2", "team_size": 6, "mode": None,
                  "world": w, "iterations": a, "cleared": True, "enemy_speed": None, "enemy_seen_range": None},
                 {"experiment": "teams", "map": "map4", "team": "homogeneous", "team_size": 6, "mode": None,
                  "world": w, "iterations": 1000, "cleared": True, "enemy_speed": None, "enemy_seen_range": None}]
    h = next(h for h in second_stage.power(rows) if h["claim"] == "C2")
    d = [math.log(1.5 if w % 2 else 1.2) for w in range(30)]
    mean, sd = sum(d) / 30, (sum((x - sum(d) / 30) ** 2 for x in d) / 29) ** 0.5
    assert h["worlds_needed"] == math.ceil(((1.6449 + 0.8416) * sd / abs(mean - math.log(1.25))) ** 2)
    assert h["sd_log"] == round(sd, 4) and h["decided"]        # 1.34 [1.30, 1.39] at 90 %: above 1.25


def test_a_policy_pair_written_again_unchanged_keeps_its_file(tmp_path, monkeypatch):
    """experiments.policies.write_policies: the same tables and provenance leave the files
    byte for byte (code_version stays the commit that first wrote them); another table or
    another provenance field rewrites them."""
    from roleswitch_robot.core.states import FEASIBLE_STATES
    from roleswitch_sim.experiments.protocol import policies
    rng = np.random.default_rng(5)
    qs = [1.0 + rng.random((48, 3)) for _ in range(2)]
    prov = {"seed": 7, "trials": 30, "learning_rate": 0.1, "sensor": "all_round", "shipped_by": ["a", 1]}
    monkeypatch.setattr(policies, "code_version", lambda: "aaaaaaa")
    first = policies.write_policies(tmp_path, "lab", qs, prov)
    before = [p.read_bytes() for p in first]
    monkeypatch.setattr(policies, "code_version", lambda: "bbbbbbb")
    assert policies.write_policies(tmp_path, "lab", qs, prov) == first
    assert [p.read_bytes() for p in first] == before                          # nothing rewritten
    qs[1][FEASIBLE_STATES[3], 0] += 0.5
    policies.write_policies(tmp_path, "lab", qs, prov)
    assert first[0].read_bytes() == before[0] and first[1].read_bytes() != before[1]
    assert b"bbbbbbb" in first[1].read_bytes()
    policies.write_policies(tmp_path, "lab", qs, prov | {"trials": 31})
    assert first[0].read_bytes() != before[0]


def test_experiments_all_resumed_on_the_committed_results_rewrites_them_byte_for_byte(tmp_path):
    """The protocol is a pure function of its rows: `experiments all` resumed on a copy of
    docs/results and policies/ runs nothing and writes every file back byte for byte (rows,
    summary, plots, tune_best, policy_shares, the policy files)."""
    import shutil
    out, pol = tmp_path / "results", tmp_path / "policies"
    out.mkdir()
    for f in (ROOT / "docs" / "results").iterdir():
        if f.is_file():
            shutil.copy2(f, out / f.name)
    shutil.copytree(ROOT / "policies", pol)
    r = experiments("all", "--out", str(out), "--policies", str(pol), "--workers", "1")
    assert r.returncode == 0, r.stderr[-2000:]
    assert ", resuming" not in r.stdout and r.stdout.count("configurations already in") >= 9, r.stdout[-2000:]
    changed = [f.name for f in out.iterdir() if f.read_bytes() != (ROOT / "docs" / "results" / f.name).read_bytes()]
    changed += [str(f.relative_to(pol)) for f in pol.rglob("*.yaml")
                if f.read_bytes() != (ROOT / "policies" / f.relative_to(pol)).read_bytes()]
    assert not changed, changed
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in (ROOT / "docs" / "results").iterdir()
                                                            if p.is_file())
