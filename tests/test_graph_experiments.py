"""The graph experiments' rules on data with a known answer (no ROS): graph_learning's
"learns like the engine", transfer's rules and its comparison of two pairs."""
from __future__ import annotations

import numpy as np


def test_the_graph_learning_rule_on_curves_with_a_known_answer():
    from roleswitch_sim.experiments.graph.graph_learning import verdict
    rng = np.random.default_rng(3)
    engine = np.exp(rng.normal(np.log(np.linspace(3000, 800, 30)), 0.3, size=(50, 30))).round().astype(int).tolist()
    like = np.exp(np.log(np.linspace(3000, 800, 30)) + rng.normal(0, 0.1, 30)).round().astype(int).tolist()
    v = verdict(engine, like)
    assert v["learns_like_the_engine"] and v["inside"] >= 27, v["inside"]
    stuck = [3000] * 30                                    # never learns: late trials far above the band
    v = verdict(engine, stuck)
    assert not v["learns_like_the_engine"] and v["late_graph"] > v["late_band"][1]



def test_the_graph_learning_rule_by_blocks_counts_all_dead_runs_as_not_cleared():
    """Per block of 10 trials the engine's pooled clear rate must lie inside the Wilson
    95 % interval of the graph's k of 10."""
    from roleswitch_sim.experiments.graph.graph_learning import blocks
    engine = [[t >= 10 or w % 2 == 0 for t in range(30)] for w in range(50)]     # 50 %, then 100 %
    graph = [t % 2 == 0 for t in range(10)] + [True] * 20                       # 5 of 10, then 10 and 10
    b = blocks(engine, graph)
    assert [x["graph_cleared"] for x in b] == [5, 10, 10] and [x["engine_rate"] for x in b] == [0.5, 1.0, 1.0]
    assert all(x["inside"] for x in b)
    dead = [t % 2 == 0 for t in range(10)] + [True] * 10 + [False] * 6 + [True] * 4   # 4 of 10 late
    assert [x["inside"] for x in blocks(engine, dead)] == [True, True, False]


def _transfer_rows(condition, seeds, cleared, shares, counts=None, sensor_counts=None):
    row = {"iterations": 1000, "first_divergence": 1, "equal_to_engine": False, "lockstep_timeouts": 0,
           "trigger_counts": counts or {t: [90, 0, 10, 900] for t in ("detect_enemy", "is_invasion", "detect_dead",
                                                                     "is_dieoff")}}
    if sensor_counts is not None:
        row["sensor_trigger_counts"] = sensor_counts
    return [{"condition": condition, "seed": s, "cleared": cleared(s), "role_shares": shares, **row} for s in seeds]


def test_a_camera_condition_transfers_by_the_rule_written_before_the_run():
    """(i) the clear-rate difference's interval inside +-10 points, (ii) every role share
    within 5 points of the twin's, (iii) every trigger's recall against the twin's camera
    sensor >= 90 %; each camera condition against the twin with its own camera's sensor."""
    from roleswitch_sim.experiments.graph.transfer import summarise
    seeds = range(1, 101)
    shares = [[0.9, 0.05, 0.05], [0.3, 0.3, 0.4]]
    good = {t: [95, 1, 5, 900] for t in ("detect_enemy", "is_invasion", "detect_dead", "is_dieoff")}
    twin = _transfer_rows("engine_camera", seeds, lambda s: s % 4 != 0, shares)
    same = _transfer_rows("graph_camera", seeds, lambda s: s % 4 != 0, shares, sensor_counts=good)
    res = summarise(twin + same)["graph_camera"]
    assert res["twin"] == "engine_camera" and res["clear_difference"][0] == 0.0 and res["transfers"]
    # the real camera is never judged against the ideal camera's twin
    assert "graph_real_camera" not in summarise(twin + [dict(r, condition="graph_real_camera") for r in same])
    worse = _transfer_rows("graph_camera", seeds, lambda s: s % 4 != 0 and s % 5 != 0, shares, sensor_counts=good)
    assert not summarise(twin + worse)["graph_camera"]["transfers"]            # 20 fewer cleared: (i) fails
    moved = _transfer_rows("graph_camera", seeds, lambda s: s % 4 != 0, [[0.83, 0.1, 0.07], [0.3, 0.3, 0.4]],
                           sensor_counts=good)
    assert not summarise(twin + moved)["graph_camera"]["transfers"]            # a share 7 points off: (ii)
    blind = dict(good, detect_dead=[85, 0, 15, 900])
    low = _transfer_rows("graph_camera", seeds, lambda s: s % 4 != 0, shares, sensor_counts=blind)
    assert not summarise(twin + low)["graph_camera"]["transfers"]              # recall 85 %: (iii)
    unknown = _transfer_rows("graph_camera", seeds, lambda s: s % 4 != 0, shares)
    assert not summarise(twin + unknown)["graph_camera"]["transfers"]          # no sensor counts: not judged yes


def test_comparing_two_pairs_in_one_condition_is_paired_by_seed():
    from roleswitch_sim.experiments.graph.transfer import compare_pairs
    a = [{"condition": "graph_camera", "seed": s, "cleared": s % 3 == 0} for s in range(1, 31)]
    b = [{"condition": "graph_camera", "seed": s, "cleared": s % 3 != 1} for s in range(1, 31)]
    res = compare_pairs(a, b, "graph_camera")
    assert (res["cleared_a"], res["cleared_b"]) == (10, 20) and res["better"] and res["difference"][0] > 0.3
    assert not compare_pairs(b, a, "graph_camera")["better"]


def test_a_training_never_replaces_a_pair_shipped_for_another_sensor(tmp_path):
    from roleswitch_robot.core.policy import load_policy
    from roleswitch_sim.experiments.protocol.policies import write_policies
    q = [np.zeros((48, 3)), np.ones((48, 3))]
    write_policies(tmp_path, "lab", q, {"sensor": "camera"})            # the shipped camera pair
    written = write_policies(tmp_path, "lab", q[::-1], {"sensor": "all_round"})
    assert written[0] == tmp_path / "all_round" / "lab_robot1.yaml"
    assert load_policy(tmp_path / "lab_robot1.yaml")[1]["sensor"] == "camera"
    again = write_policies(tmp_path, "lab", q, {"sensor": "camera"})   # the same sensor: replaced in place
    assert again[0] == tmp_path / "lab_robot1.yaml"


def test_a_team_of_four_is_written_read_and_tabled_robot_by_robot(tmp_path):
    """A team's size goes from its policy files to the transfer runs (team_size), to the
    version of its tables and to the table's share columns; a missing robot is named."""
    import pytest

    from roleswitch_sim.experiments.graph import transfer
    from roleswitch_sim.experiments.protocol import policies
    q = [np.full((48, 3), float(i)) for i in range(4)]
    policies.write_policies(tmp_path, "lab", q, {"sensor": "camera_ideal"})
    assert transfer.team_size(tmp_path) == 4
    v4 = transfer.policy_version(tmp_path)
    policies.write_policies(tmp_path / "pair", "lab", q[:2], {"sensor": "camera_ideal"})
    assert transfer.team_size(tmp_path / "pair") == 2 and transfer.policy_version(tmp_path / "pair") != v4
    shares = [[0.9, 0.05, 0.05], [0.3, 0.3, 0.4], [0.5, 0.5, 0.0], [0.2, 0.1, 0.7]]
    rows = _transfer_rows("engine_camera", range(1, 11), lambda s: s % 2 == 0, shares)
    text = transfer.table(transfer.summarise(rows))
    assert "robot4 F/S/M %" in text and "| 20 / 10 / 70 |" in text
    (tmp_path / "lab_robot3.yaml").unlink()
    with pytest.raises(SystemExit, match="lab_robot3.yaml"):
        transfer.team_size(tmp_path)
    text = policies.format_share_table("lab", policies.share_table(q))
    assert "4-robot" in text and "r4 all/com" in text


def test_the_team_size_claim_by_its_rule():
    """C8: supported when every larger team's paired interval lies above the pair's clear
    rate in every condition, contradicted when one lies entirely below, else not decided."""
    from roleswitch_sim.experiments.graph.transfer import compare_pairs, judge_teams
    pair = [{"condition": "graph_camera", "seed": s, "cleared": s % 2 == 0} for s in range(1, 101)]
    more = [{"condition": "graph_camera", "seed": s, "cleared": s % 5 != 0} for s in range(1, 101)]
    same = [dict(r) for r in pair]
    fewer = [{"condition": "graph_camera", "seed": s, "cleared": s % 10 == 0} for s in range(1, 101)]
    up, flat, down = (compare_pairs(pair, rows, "graph_camera") for rows in (more, same, fewer))
    assert judge_teams([up, up]) == "supported"
    assert judge_teams([up, flat]) == "not decided"
    assert judge_teams([up, down]) == "contradicted"


def test_a_change_seen_through_one_camera_reruns_only_that_cameras_rows(monkeypatch, tmp_path):
    """transfer.current: a camera row is kept when the name it carries is today's behaviour
    of the camera it saw through (version.same_camera), whatever the other camera did."""
    from roleswitch_sim.experiments.graph import transfer
    from roleswitch_sim.experiments.provenance import version
    # the rows ran on the lab: its scenes' vision decides ("vision:lab"), not the probe of
    # every map, which here moved through both cameras (a change to far poles only)
    assert transfer.ROW_VISION == "vision:lab"
    today = {("vision:lab", "ideal"): "vi", ("vision:lab", "real_camera"): "vr2",
             ("vision", "ideal"): "vi-all-2", ("vision", "real_camera"): "vr-all-2",
             ("sensor", "ideal"): "si", ("sensor", "real_camera"): "sr"}
    monkeypatch.setattr(version, "_raw", lambda kind, model: today[kind, model])
    monkeypatch.setattr(version, "_aliases", lambda: {"vision:lab": {"both0": {"ideal": "vi", "real_camera": "vr1"}},
                                                       "vision": {"both0": {"ideal": "vi-all-1", "real_camera": "vr-all-1"}},
                                                       "sensor": {"both0": {"ideal": "si", "real_camera": "sr"}}})
    monkeypatch.setattr(transfer, "policy_version", lambda p: "pol")
    monkeypatch.setattr(transfer, "engine_version", lambda m: "eng")
    base = {"policies": "pol", "engine_version": "eng", "seed": 1}
    rows = [dict(base, condition="graph_camera", vision_version="both0", sensor_version="both0"),
            dict(base, condition="graph_real_camera", vision_version="both0", sensor_version="both0"),
            dict(base, condition="engine_real_camera", sensor_version="both0"),
            dict(base, condition="engine_camera", sensor_version="si-old"),
            dict(base, condition="engine")]
    kept = {r["condition"] for r in transfer.current(rows, tmp_path)}
    assert kept == {"graph_camera", "engine_real_camera", "engine"}
    assert transfer.camera_versions("graph_real_camera") == {"vision_version": "vr2", "sensor_version": "both0"}
    assert transfer.camera_versions("engine_camera") == {"sensor_version": "both0"}
    assert transfer.camera_versions("graph_geometric") == {}
