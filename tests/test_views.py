"""The shipped RViz config and Foxglove layout: the generator's output, well-formed, and
naming the graph's topics (the MCAP test in test_graph checks that those carry data)."""
from __future__ import annotations

import json
import subprocess
import sys

import yaml

from conftest import ROOT
from roleswitch_sim.tools.views import foxglove_layout, referenced_topics, rviz_config

CONFIG = ROOT / "ros_ws" / "src" / "roleswitch_sim" / "config"


def test_the_shipped_views_are_the_generators_output_for_the_two_robot_demo():
    assert (CONFIG / "roleswitch.rviz").read_text() == rviz_config(2)
    assert (CONFIG / "foxglove_layout.json").read_text() == foxglove_layout(2)


def test_views_scale_with_the_team_and_name_frames_and_topics_a_viewer_needs():
    rviz = yaml.safe_load(rviz_config(4))
    vm = rviz["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "world"
    names = [d["Name"] for d in vm["Displays"]]
    assert {"TF", "World", "robot4 sonar", "robot4 pose", "robot1 camera"} <= set(names)
    fox = json.loads(foxglove_layout(4))
    panels = set(fox["configById"])

    def leaves(node):
        return {node} if isinstance(node, str) else leaves(node["first"]) | leaves(node["second"])
    assert leaves(fox["layout"]) == panels               # every configured panel is placed, none twice
    assert {"/robot4/sonar/cloud", "/world_status", "/robot1/camera/blob_markers", "/diagnostics"} <= \
        referenced_topics(4)


def test_the_views_cli_writes_both_files_and_refuses_a_bad_team_size(tmp_path):
    cmd = [sys.executable, "-m", "roleswitch_sim.tools.views", "--out", str(tmp_path)]
    assert subprocess.run(cmd + ["--robots", "3"], capture_output=True, text=True, timeout=60).returncode == 0
    assert (tmp_path / "roleswitch.rviz").read_text() == rviz_config(3)
    bad = subprocess.run(cmd + ["--robots", "0"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--robots: expected 1..256, got 0" in bad.stderr
