"""robot_params: the map's robot as a ROS parameters file, so the node graph runs the
engine's robot (`MapSpec.robot_params`: RobotParams with the map's `robot:` section).

    roleswitch_sim robot_params --map lab --out sim_out/robot_params.yaml

scripts/sim.sh passes it after the shipped robot.yaml (`--params-file robot.yaml
--params-file this`): both are `/**:` sections, so this one's core values replace
robot.yaml's (which are the lab robot's, for hardware), and `-p` on the command line
still wins over both. `learning` is left out: it is a bool at role_selector and sim.sh
sets it.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys

import yaml

from roleswitch_robot.files import atomic_path

from ..world.maps import MapError, load_map

LEFT_OUT = ("learning",)


def robot_parameters(map_name: str) -> dict[str, float]:
    p = load_map(map_name).robot_params()
    return {f.name: float(getattr(p, f.name)) for f in dataclasses.fields(p) if f.name not in LEFT_OUT}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="robot_params", description=__doc__.split("\n")[0])
    ap.add_argument("--map", required=True, help="map name or YAML path")
    ap.add_argument("--out", required=True, help="parameters file to write (atomic)")
    a = ap.parse_args(argv)
    try:
        params = robot_parameters(a.map)
    except MapError as e:
        print(f"robot_params: {e}", file=sys.stderr)
        return 2
    with atomic_path(a.out) as tmp:
        with open(tmp, "w") as f:
            f.write(f"# the robot of map {a.map} (roleswitch_sim robot_params): generated, don't edit\n")
            yaml.safe_dump({"/**": {"ros__parameters": params}}, f, sort_keys=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
