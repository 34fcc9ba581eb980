"""The graph experiments' rules on data with a known answer (no ROS): graph_learning's
"learns like the engine", transfer's comparison of two pairs."""
from __future__ import annotations

import numpy as np


def test_the_graph_learning_rule_on_curves_with_a_known_answer():
    from roleswitch_sim.experiments.graph_learning import verdict
    rng = np.random.default_rng(3)
    engine = np.exp(rng.normal(np.log(np.linspace(3000, 800, 30)), 0.3, size=(50, 30))).round().astype(int).tolist()
    like = np.exp(np.log(np.linspace(3000, 800, 30)) + rng.normal(0, 0.1, 30)).round().astype(int).tolist()
    v = verdict(engine, like)
    assert v["learns_like_the_engine"] and v["inside"] >= 27, v["inside"]
    stuck = [3000] * 30                                    # never learns: late trials far above the band
    v = verdict(engine, stuck)
    assert not v["learns_like_the_engine"] and v["late_graph"] > v["late_band"][1]



def test_comparing_two_pairs_in_one_condition_is_paired_by_seed():
    from roleswitch_sim.experiments.transfer import compare_pairs
    a = [{"condition": "graph_camera", "seed": s, "cleared": s % 3 == 0} for s in range(1, 31)]
    b = [{"condition": "graph_camera", "seed": s, "cleared": s % 3 != 1} for s in range(1, 31)]
    res = compare_pairs(a, b, "graph_camera")
    assert (res["cleared_a"], res["cleared_b"]) == (10, 20) and res["better"] and res["difference"][0] > 0.3
    assert not compare_pairs(b, a, "graph_camera")["better"]


def test_a_training_never_replaces_a_pair_shipped_for_another_sensor(tmp_path):
    from roleswitch_robot.core.policy import load_policy
    from roleswitch_sim.experiments.policies import write_policies
    q = [np.zeros((48, 3)), np.ones((48, 3))]
    write_policies(tmp_path, "lab", q, {"sensor": "camera"})            # the shipped camera pair
    written = write_policies(tmp_path, "lab", q[::-1], {"sensor": "all_round"})
    assert written[0] == tmp_path / "all_round" / "lab_robot1.yaml"
    assert load_policy(tmp_path / "lab_robot1.yaml")[1]["sensor"] == "camera"
    again = write_policies(tmp_path, "lab", q, {"sensor": "camera"})   # the same sensor: replaced in place
    assert again[0] == tmp_path / "lab_robot1.yaml"
