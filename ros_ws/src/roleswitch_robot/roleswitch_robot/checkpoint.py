"""Checkpoints of learning on the graph: what each process needs to start trial K exactly as
an uninterrupted training would, written at every trial boundary.

    <root>/trial_K/robotN.yaml            role_selector: the table after trial K-1 (a policy
                                           file) + provenance.learner {next_trial, stream}
    <root>/trial_K/robotN.behaviour.json  behaviour: {next_trial, robot_stream}
    <root>/trial_K/world.json             world_sim: {next_trial, robots, streams, curve}

Each file is written atomically (temp file, then rename), so a crash leaves the previous
file or none; a file that is there but does not load (torn by a disk, edited by hand) is
named and skipped, and the resume point is the last trial whose files all load. Random
stream states are splitmix64 counters (uint64), stored as integers.

    python -m roleswitch_robot.checkpoint resume-point ROOT --robots N   # prints K (0: none)
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .core.policy import PolicyError, load_policy, save_policy
from .files import atomic_path


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used (the message names it and says why)."""


def trial_dir(root: str | Path, k: int) -> Path:
    return Path(root) / f"trial_{k}"


def learner_path(root: str | Path, k: int, robot_index: int) -> Path:
    return trial_dir(root, k) / f"robot{robot_index}.yaml"


def behaviour_path(root: str | Path, k: int, robot_index: int) -> Path:
    return trial_dir(root, k) / f"robot{robot_index}.behaviour.json"


def world_path(root: str | Path, k: int) -> Path:
    return trial_dir(root, k) / "world.json"


def _u64(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2**64:
        raise CheckpointError(f"{where}: expected a stream state (an integer in [0, 2^64)), got {v!r}")
    return v


def _write_json(path: Path, doc: dict) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, default=lambda o: o.item()) + "\n")   # numpy scalars


def _read_json(path: Path, keys: tuple[str, ...]) -> dict:
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as e:
        raise CheckpointError(f"{path}: cannot read: {e.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CheckpointError(f"{path}: torn or not JSON ({e})") from None
    missing = [k for k in keys if not isinstance(doc, dict) or k not in doc]
    if missing:
        raise CheckpointError(f"{path}: missing field '{missing[0]}'")
    return doc


def _check_trial(doc: dict, k: int, path: Path) -> None:
    if doc.get("next_trial") != k:
        raise CheckpointError(f"{path}: field 'next_trial' is {doc.get('next_trial')!r}, its folder says {k}")


# ---- role_selector
def save_learner_policy(path: str | Path, q, provenance: dict, next_trial: int, stream: int,
                        decisions: int = 0) -> Path:
    """The table as a policy whose provenance.learner (next trial, learner stream state,
    decisions so far) lets a role_selector that loads it go on where this one stopped."""
    save_policy(path, q, provenance | {"learner": {"next_trial": int(next_trial), "stream": int(stream),
                                                   "decisions": int(decisions)}})
    return Path(path)


def save_learner(root: str | Path, k: int, robot_index: int, q, provenance: dict, stream: int,
                 decisions: int = 0) -> Path:
    """role_selector's checkpoint at the start of trial k (root/trial_k/robotN.yaml)."""
    return save_learner_policy(learner_path(root, k, robot_index), q, provenance, k, stream, decisions)


def learner_state(provenance: dict, src: str | Path) -> tuple[int, int, int]:
    """(next trial, learner stream state, decisions) of a loaded policy's provenance.learner;
    CheckpointError naming `src` when it is not a checkpoint or a field is bad."""
    learner = provenance.get("learner")
    if not isinstance(learner, dict) or "next_trial" not in learner or "stream" not in learner:
        raise CheckpointError(f"{src}: a policy, not a checkpoint (no provenance.learner with next_trial, stream)")
    k, decisions = learner["next_trial"], learner.get("decisions", 0)
    for name, v in (("next_trial", k), ("decisions", decisions)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise CheckpointError(f"{src}: provenance.learner.{name}: expected an integer >= 0, got {v!r}")
    return k, _u64(learner["stream"], f"{src}: provenance.learner.stream"), decisions


def load_learner(path: str | Path) -> tuple[Any, dict, int, int]:
    """(Q, provenance, next trial, learner stream state) of a role_selector checkpoint."""
    try:
        q, prov = load_policy(path)
    except PolicyError as e:
        raise CheckpointError(str(e)) from None
    k, stream, _ = learner_state(prov, path)
    return q, prov, k, stream


# ---- behaviour
def save_behaviour(root: str | Path, k: int, robot_index: int, robot_stream: int) -> Path:
    path = behaviour_path(root, k, robot_index)
    _write_json(path, {"next_trial": int(k), "robot_index": int(robot_index), "robot_stream": int(robot_stream)})
    return path


def load_behaviour(path: str | Path) -> tuple[int, int]:
    """(next trial, robot stream state) of a behaviour checkpoint."""
    doc = _read_json(Path(path), ("next_trial", "robot_stream"))
    return int(doc["next_trial"]), _u64(doc["robot_stream"], f"{path}: robot_stream")


# ---- world_sim
def save_world(root: str | Path, k: int, robots: int, streams: list[int], curve: list[dict]) -> Path:
    path = world_path(root, k)
    _write_json(path, {"next_trial": int(k), "robots": int(robots), "streams": [int(s) for s in streams],
                       "curve": curve})
    return path


def load_world(path: str | Path) -> dict:
    doc = _read_json(Path(path), ("next_trial", "robots", "streams", "curve"))
    for j, s in enumerate(doc["streams"]):
        _u64(s, f"{path}: streams[{j}]")
    if not isinstance(doc["curve"], list) or len(doc["curve"]) != doc["next_trial"]:
        raise CheckpointError(f"{path}: field 'curve': expected {doc['next_trial']} trial rows")
    return doc


def resume_point(root: str | Path, robots: int) -> tuple[int, list[str]]:
    """The last trial K whose checkpoint files all load (0 = none: start afresh), and one
    line per file that was there but could not be used."""
    root = Path(root)
    ks = sorted((int(p.name.split("_", 1)[1]) for p in root.glob("trial_*")
                 if p.is_dir() and p.name.split("_", 1)[1].isdigit()), reverse=True)
    problems: list[str] = []
    for k in ks:
        try:
            _check_trial(load_world(world_path(root, k)), k, world_path(root, k))
            for i in range(1, robots + 1):
                if load_learner(learner_path(root, k, i))[2] != k:
                    raise CheckpointError(f"{learner_path(root, k, i)}: next_trial is not {k}")
                if load_behaviour(behaviour_path(root, k, i))[0] != k:
                    raise CheckpointError(f"{behaviour_path(root, k, i)}: next_trial is not {k}")
            return k, problems
        except CheckpointError as e:
            problems.append(f"trial {k} not used: {e}")
    return 0, problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roleswitch_robot.checkpoint", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rp = sub.add_parser("resume-point", help="print the trial to resume from (0: no usable checkpoint)")
    rp.add_argument("root")
    rp.add_argument("--robots", type=int, required=True)
    a = ap.parse_args(argv)
    if a.robots < 1:
        ap.error(f"--robots: expected >= 1, got {a.robots}")
    k, problems = resume_point(a.root, a.robots)
    for line in problems:
        print(f"checkpoint: {line}", file=sys.stderr)
    print(k)
    return 0


if __name__ == "__main__":
    sys.exit(main())
