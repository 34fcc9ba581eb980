"""§7: the learned 2-robot policy — role shares over the feasible states, and policy files."""
from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from roleswitch_robot.core.policy import PROVENANCE_KEYS, PolicyError, load_policy, save_policy
from roleswitch_robot.core.roles import ROLES
from roleswitch_robot.core.states import COMMON_STATES, FEASIBLE_STATES

from . import cell_comparisons
from .stats import wilson

# docs/PAPER.md §6: share of states in which each role is chosen (robot 1 all / common, robot 2 all / common) [%]
PAPER_SHARES = {
    "FORAGER": (18.5, 25.0, 51.9, 66.7),
    "MECHANIC": (37.0, 41.7, 22.2, 8.3),
    "SOLDIER": (44.5, 33.3, 25.9, 25.0),
}


def role_shares(q: np.ndarray, states: Sequence[int]) -> dict[str, float]:
    """Percentage of `states` whose greedy role is each role."""
    picks = [int(np.argmax(q[s])) for s in states]
    return {r: 100.0 * picks.count(i) / len(picks) for i, r in enumerate(ROLES)}


def share_table(qs: Sequence[np.ndarray]) -> list[dict]:
    """One row per role: ours and the paper's, per robot, over all 27 and the 12 common states."""
    rows = []
    for role in ("FORAGER", "MECHANIC", "SOLDIER"):
        row = {"role": role}
        for i, q in enumerate(qs):
            row[f"robot{i + 1}_all"] = role_shares(q, FEASIBLE_STATES)[role]
            row[f"robot{i + 1}_common"] = role_shares(q, COMMON_STATES)[role]
        p = PAPER_SHARES[role]
        row |= {"paper_robot1_all": p[0], "paper_robot1_common": p[1], "paper_robot2_all": p[2],
                "paper_robot2_common": p[3]}
        rows.append(row)
    return rows


def visited_shares(policy: str, visited: str) -> dict[str, float]:
    """Percentage of the visited feasible states whose greedy role is each role (task.policy_strings)."""
    picks = [c for c, v in zip(policy, visited) if v == "1"]
    return {r: (100.0 * picks.count(r[0]) / len(picks) if picks else float("nan")) for r in ROLES}


def choose_pair(rows: Sequence[dict], all_rows: Sequence[dict]) -> tuple[int, dict]:
    """The training to ship from a policy task's rows: among the trainings whose greedy run
    specialises (cell_comparisons.is_specialised) and clears, the one with the most visited states,
    then the fewest greedy iterations (none such: the same order over all trainings, the
    cleared first). Returns its world index in the batch and the evidence for its provenance."""
    greedy = [r for r in rows if r.get("mode") == "greedy"]
    spec = [r for r in greedy if cell_comparisons.is_specialised(r["role_shares"])]
    pool = [r for r in spec if r["cleared"]] or greedy
    best = min(pool, key=lambda r: (not r["cleared"], -sum(v.count("1") for v in r["visited"]), r["iterations"],
                                    r["trial"]))
    k, n = len(spec), len(greedy)
    lo, hi = wilson(k, n)
    base = [r for r in all_rows if r["experiment"] == "policy" and r["map"] == best["map"]
            and r.get("tag") == "random_tables" and r.get("mode") == "greedy"]
    kb = sum(cell_comparisons.is_specialised(r["role_shares"]) for r in base)
    ev = {"specialised": bool(cell_comparisons.is_specialised(best["role_shares"])),
          "trainings": n, "trainings_specialised": k, "specialised_wilson95": [round(lo, 3), round(hi, 3)]}
    if base:
        blo, bhi = wilson(kb, len(base))
        ev |= {"random_tables": len(base), "random_tables_specialised": kb,
               "random_tables_wilson95": [round(blo, 3), round(bhi, 3)]}
    return best["trial"], ev


def format_share_table(map_name: str, rows: Sequence[dict], greedy: Sequence[dict] = (), n: int = 0) -> str:
    robots = sum(1 for k in rows[0] if k.startswith("robot") and k.endswith("_all"))
    if robots != 2:
        return _format_team_shares(map_name, rows, robots, greedy, n)
    head = (f"role shares of the shipped 2-robot policy ({map_name}): % of the {len(FEASIBLE_STATES)} feasible / "
            f"{len(COMMON_STATES)} common states\n"
            f"{'role':<9} {'r1 all':>7} {'r1 com':>7} {'r2 all':>7} {'r2 com':>7}   | paper: "
            f"{'r1 all':>6} {'r1 com':>6} {'r2 all':>6} {'r2 com':>6}")
    lines = [head]
    for r in rows:
        lines.append(f"{r['role']:<9} {r['robot1_all']:7.1f} {r['robot1_common']:7.1f} {r['robot2_all']:7.1f} "
                     f"{r['robot2_common']:7.1f}   |        {r['paper_robot1_all']:6.1f} {r['paper_robot1_common']:6.1f} "
                     f"{r['paper_robot2_all']:6.1f} {r['paper_robot2_common']:6.1f}")
    return "\n".join(lines + _greedy_lines(greedy, n, 2))


def _format_team_shares(map_name: str, rows: Sequence[dict], robots: int, greedy: Sequence[dict], n: int) -> str:
    """A team of `robots` != 2: its shares per robot (the paper reports only its pair's)."""
    lines = [f"role shares of the shipped {robots}-robot policy ({map_name}): % of the {len(FEASIBLE_STATES)} "
             f"feasible / {len(COMMON_STATES)} common states (robot: all / common)",
             f"{'role':<9} " + " ".join(f"{f'r{i + 1} all/com':>13}" for i in range(robots))]
    for r in rows:
        lines.append(f"{r['role']:<9} " + " ".join(f"{r[f'robot{i + 1}_all']:6.1f}/{r[f'robot{i + 1}_common']:<6.1f}"
                                                 for i in range(robots)))
    return "\n".join(lines + _greedy_lines(greedy, n, robots))


def _greedy_lines(greedy: Sequence[dict], n: int, robots: int) -> list[str]:
    if not greedy:
        return []
    vis = [[v.count("1") for v in g["visited"]] for g in greedy]
    lines = [f"over {n} training(s): visited feasible states per robot, median "
             f"{np.median([v for team in vis for v in team]):.0f} of {len(FEASIBLE_STATES)}; "
             f"shares over visited states only, mean over trainings ({' / '.join(f'robot {i + 1}' for i in range(robots))}):"]
    for role in ROLES:
        per = [[visited_shares(g["policy"][i], g["visited"][i])[role] for g in greedy] for i in range(robots)]
        lines.append(f"  {role:<9} " + " / ".join(f"{np.nanmean(p):5.1f}" if np.isfinite(p).any() else "  —"
                                                 for p in map(np.array, per)))
    shares = np.array([[s for robot in g["role_shares"] for s in robot] for g in greedy]).mean(axis=0)
    lines.append("  time shares in the greedy runs, mean (F, S, M): " + "; ".join(
        f"robot {i + 1} " + ", ".join(f"{100 * v:.0f} %" for v in shares[3 * i:3 * i + 3]) for i in range(robots)))
    return lines


def code_version() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent, timeout=5).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def pair_folder(out_dir: str | Path, map_name: str, sensor: str) -> Path:
    """Where a pair trained with `sensor` is written: `out_dir`, unless the pair there for
    this map was trained with another sensor — then `out_dir/<sensor>/`. A training never
    replaces a pair shipped for another sensor (the lab's shipped pair is the camera's; the
    protocol's all-round §7 pair goes to policies/all_round/)."""
    first = Path(out_dir) / f"{map_name}_robot1.yaml"
    if first.exists():
        try:
            there = load_policy(first)[1].get("sensor") or "all_round"
        except PolicyError:
            there = sensor                # a broken file is replaced, as before
        if there != sensor:
            return Path(out_dir) / sensor
    return Path(out_dir)


def write_policies(out_dir: str | Path, map_name: str, qs: Sequence[np.ndarray], provenance: dict) -> list[Path]:
    """<folder>/<map>_robot<N>.yaml, one per robot, atomically; the folder: pair_folder.
    A file that already holds this table with this provenance is left as it is (its
    code_version names the commit that first wrote it), so a resumed protocol that
    changed nothing rewrites nothing."""
    paths = []
    folder = pair_folder(out_dir, map_name, provenance.get("sensor") or "all_round")
    for i, q in enumerate(qs):
        p = folder / f"{map_name}_robot{i + 1}.yaml"
        prov = provenance | {"map": map_name, "team_size": len(qs), "robot_index": i + 1}
        if not _holds(p, q, prov):
            save_policy(p, q, prov | {"code_version": code_version()})
        paths.append(p)
    return paths


def _holds(path: Path, q: np.ndarray, provenance: dict) -> bool:
    """Whether `path` is a policy with table `q` and, but for code_version, `provenance`."""
    if not path.exists():
        return False
    try:
        have_q, have = load_policy(path)
    except PolicyError:
        return False
    want = np.zeros_like(have_q)
    want[list(FEASIBLE_STATES)] = np.asarray(q, float)[list(FEASIBLE_STATES)]
    have.pop("code_version", None)
    return bool(np.array_equal(have_q, want)) and have == _as_saved(provenance)


def _as_saved(provenance: dict) -> dict:
    """`provenance` as a policy file gives it back (save_policy's keys, through YAML), without code_version."""
    doc = {k: provenance.get(k) for k in PROVENANCE_KEYS} | dict(provenance)
    doc.pop("code_version", None)
    return yaml.safe_load(yaml.safe_dump(doc))
