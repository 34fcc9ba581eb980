"""Viewer set-ups for a running graph or its MCAP: an RViz 2 config and a Foxglove layout.

    python -m roleswitch_sim.tools.views [--robots 2] [--out DIR]

writes DIR/roleswitch.rviz and DIR/foxglove_layout.json for robots /robot1..N (the files
shipped in ros_ws/src/roleswitch_sim/config/ are this command's output for 2 robots, the
lab demo; a test keeps them equal). Both show the world from above in the `world` frame
(/tf, /tf_static): /world_markers (arena objects and robot trails), each robot's pose and
sonar cloud, robot1's camera with its decoded poles outlined (camera/blob_markers), and
in Foxglove a plot of mines left and the /diagnostics summary.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from roleswitch_robot.files import atomic_path

SONAR_RGB = ("255; 80; 80", "80; 220; 80", "80; 160; 255", "255; 200; 0")   # per robot, cycling


def _topic(name: str, best_effort: bool = False, depth: int = 5) -> dict:
    return {"Value": name, "Depth": depth, "Durability Policy": "Volatile", "History Policy": "Keep Last",
            "Reliability Policy": "Best Effort" if best_effort else "Reliable"}


def rviz_config(robots: int) -> str:
    """An RViz 2 display config (YAML, RViz's own format)."""
    displays = [
        {"Class": "rviz_default_plugins/Grid", "Name": "Grid", "Enabled": True, "Reference Frame": "world",
         "Cell Size": 1, "Plane Cell Count": 60, "Offset": {"X": 0, "Y": 0, "Z": 0}},
        {"Class": "rviz_default_plugins/TF", "Name": "TF", "Enabled": True, "Show Names": False,
         "Show Axes": True, "Marker Scale": 0.5},
        {"Class": "rviz_default_plugins/MarkerArray", "Name": "World", "Enabled": True,
         "Topic": _topic("/world_markers")},
    ]
    for i in range(1, robots + 1):
        ns = f"/robot{i}"
        displays.append({"Class": "rviz_default_plugins/Odometry", "Name": f"robot{i} pose", "Enabled": True,
                         "Topic": _topic(f"{ns}/pose"), "Keep": 1, "Shape": {"Value": "Arrow"}})
        displays.append({"Class": "rviz_default_plugins/PointCloud2", "Name": f"robot{i} sonar", "Enabled": True,
                         "Topic": _topic(f"{ns}/sonar/cloud", best_effort=True), "Style": "Spheres",
                         "Size (m)": 0.06, "Color Transformer": "FlatColor",
                         "Color": SONAR_RGB[(i - 1) % len(SONAR_RGB)], "Decay Time": 0})
    displays.append({"Class": "rviz_default_plugins/Image", "Name": "robot1 camera", "Enabled": True,
                     "Topic": _topic("/robot1/camera/image_raw", best_effort=True), "Normalize Range": True})
    doc = {
        "Panels": [{"Class": "rviz_common/Displays", "Name": "Displays"},
                   {"Class": "rviz_common/Views", "Name": "Views"}],
        "Visualization Manager": {
            "Class": "", "Name": "root", "Enabled": True, "Displays": displays,
            "Global Options": {"Fixed Frame": "world", "Background Color": "48; 48; 48", "Frame Rate": 30},
            "Tools": [{"Class": "rviz_default_plugins/MoveCamera"}, {"Class": "rviz_default_plugins/Select"},
                      {"Class": "rviz_default_plugins/Measure"}],
            "Views": {"Current": {"Class": "rviz_default_plugins/TopDownOrtho", "Name": "Current View",
                                  "Target Frame": "world", "Scale": 120, "X": 2.4, "Y": 1.8, "Angle": 0}},
        },
        "Window Geometry": {"Width": 1400, "Height": 900},
    }
    return "# roleswitch: RViz 2 config (python -m roleswitch_sim.tools.views writes it)\n" + \
        yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


def foxglove_layout(robots: int) -> str:
    """A Foxglove layout (Layouts -> Import from file)."""
    topics = {"/world_markers": {"visible": True}}
    for i in range(1, robots + 1):
        topics[f"/robot{i}/pose"] = {"visible": True, "type": "arrow"}
        topics[f"/robot{i}/sonar/cloud"] = {"visible": True, "pointSize": 6, "colorMode": "flat",
                                           "flatColor": "#" + "".join(f"{int(c):02x}" for c in
                                                                      SONAR_RGB[(i - 1) % len(SONAR_RGB)].split("; "))}
    config = {
        "3D!world": {"followMode": "follow-none", "followTf": "world", "topics": topics,
                     "cameraState": {"perspective": False, "distance": 8, "phi": 0, "thetaOffset": 0,
                                     "targetOffset": [2.4, 1.8, 0], "target": [0, 0, 0],
                                     "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01, "far": 500},
                     "layers": {"grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": "world",
                                         "size": 60, "divisions": 60, "lineWidth": 1}},
                     "scene": {"transforms": {"showLabel": False}}},
        "Image!camera": {"imageMode": {"imageTopic": "/robot1/camera/image_raw",
                                       "annotations": {"/robot1/camera/blob_markers": {"visible": True}}}},
        "Plot!mines": {"title": "mines left", "paths": [{"value": "/world_status.mines_left", "enabled": True,
                                                         "timestampMethod": "receiveTime"}],
                       "showLegend": True, "showXAxisLabels": True, "showYAxisLabels": True},
        "DiagnosticSummary!health": {"minLevel": 0, "topicToRender": "/diagnostics"},
    }
    layout = {"direction": "row", "splitPercentage": 60, "first": "3D!world",
              "second": {"direction": "column", "splitPercentage": 45, "first": "Image!camera",
                         "second": {"direction": "column", "first": "Plot!mines",
                                    "second": "DiagnosticSummary!health"}}}
    doc = {"configById": config, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
           "layout": layout}
    return json.dumps(doc, indent=2) + "\n"


def referenced_topics(robots: int) -> set[str]:
    """Every topic the two views read (the MCAP test checks the graph publishes them)."""
    doc = yaml.safe_load(rviz_config(robots))
    out = {d["Topic"]["Value"] for d in doc["Visualization Manager"]["Displays"] if "Topic" in d}
    fox = json.loads(foxglove_layout(robots))["configById"]
    out |= set(fox["3D!world"]["topics"]) | {fox["Image!camera"]["imageMode"]["imageTopic"]}
    out |= set(fox["Image!camera"]["imageMode"]["annotations"])
    out |= {p["value"].split(".")[0] for p in fox["Plot!mines"]["paths"]} | {fox["DiagnosticSummary!health"]["topicToRender"]}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roleswitch_sim.tools.views", description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=2, help="robots /robot1..N (default 2)")
    ap.add_argument("--out", type=Path, default=Path("."), help="folder to write into (default .)")
    a = ap.parse_args(argv)
    if not 1 <= a.robots <= 256:
        ap.error(f"--robots: expected 1..256, got {a.robots}")
    a.out.mkdir(parents=True, exist_ok=True)
    for name, text in (("roleswitch.rviz", rviz_config(a.robots)), ("foxglove_layout.json", foxglove_layout(a.robots))):
        with atomic_path(a.out / name) as tmp:
            tmp.write_text(text)
        print(f"wrote {a.out / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
