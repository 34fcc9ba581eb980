"""Transfer, measured: a lab pair (learning off) on seeds of the lab, in these conditions —

    engine             the engine's twin of the graph's robot (the camera's field of view,
                       sonar avoidance: experiments.engine_twin)
    engine_camera      the same twin sensing with the camera sensor of the ideal camera
    engine_real_camera the same twin sensing with the camera sensor of the real camera
    graph_geometric    the node graph, lockstep, world_sim's geometric perception
    graph_camera       the node graph, lockstep, rendered images through blob_detector
    graph_real_camera  the same through the real-camera model (camera_model real_camera)

— each run to its end or 15,000 iterations. Each graph condition is compared with its twin
(TWINS): graph_geometric with engine, each camera with the twin that senses with that
camera's sensor. One row per (condition, seed) in OUT/runs.jsonl (a rerun resumes: rows of
the same policies and code are kept; --jobs N runs N graph runs at once, each on its own
ROS domain); `report` writes the table and its verdicts, by the rules written in
docs/REPRODUCTION.md before the run, into the doc's marked section.

    rs_run roleswitch_sim transfer run --out results/transfer --seeds 1-100 --jobs 2
    rs_run roleswitch_sim transfer report --out results/transfer --write-doc docs/REPRODUCTION.md
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ...nodes.trigger_log import UNKNOWN, triggers_path
from ...world.run_trace import Trace, first_divergence
from ..protocol.report import publish, replace_section
from ..protocol.stats import paired_difference, paired_ratio, wilson
from ..provenance.version import engine_version, same_camera, sensor_version, vision_version
from .engine_twin import load_trace, run_twin, twin_worlds

ROOT = Path(os.environ.get("ROLESWITCH_ROOT") or Path(__file__).resolve().parents[6])   # the checkout (scripts/)
CONDITIONS = ("engine", "engine_camera", "engine_real_camera", "graph_geometric", "graph_camera",
              "graph_real_camera")
TWIN_CAMERA = {"engine": None, "engine_camera": "ideal", "engine_real_camera": "real_camera"}   # the twins' sensor
TWINS = {"graph_geometric": "engine", "graph_camera": "engine_camera", "graph_real_camera": "engine_real_camera"}
GRAPH_ARGS = {"graph_geometric": ["--perception", "geometric"], "graph_camera": [],
              "graph_real_camera": ["--camera-model", "real_camera"]}
MAX_ITERATIONS = 15_000
TRIGGERS = ("detect_enemy", "is_invasion", "detect_dead", "is_dieoff")
BITS = (8, 4, 2, 1)
# the camera conditions' rule (docs/REPRODUCTION.md, "What the camera sees"), written before the run
CLEAR_POINTS = 10.0      # the paired clear-rate difference's 95 % interval inside +-this many points
SHARE_POINTS = 5.0       # each robot's mean share of each role within this many points of the twin's
MIN_RECALL = 0.90        # every trigger's recall against the twin's camera sensor, same world states
FIRST_DOMAIN = 140       # --jobs N: the graph runs use ROS domains D..D+N-1, D = $ROS_DOMAIN_ID or this


def team_size(policies: Path) -> int:
    """The robots of the lab team in `policies`: its robot 1's provenance team_size (a pair
    if it has none); every one of their files must be there."""
    from roleswitch_robot.core.policy import load_policy
    n = int(load_policy(policies / "lab_robot1.yaml")[1].get("team_size") or 2)
    missing = [f"lab_robot{i}.yaml" for i in range(1, n + 1) if not (policies / f"lab_robot{i}.yaml").exists()]
    if missing:
        raise SystemExit(f"transfer: {policies} holds a team of {n} (lab_robot1.yaml team_size) but not {missing[0]}")
    return n


def policy_version(policies: Path) -> str:
    """A hash of the team's tables (not of the files: a rewrite with new provenance keeps it)."""
    from roleswitch_robot.core.policy import load_policy
    h = hashlib.sha256()
    for i in range(1, team_size(policies) + 1):
        h.update(load_policy(policies / f"lab_robot{i}.yaml")[0].tobytes())
    return h.hexdigest()[:12]


def _shares(role_time: np.ndarray) -> list[list[float]]:
    tot = role_time.sum(axis=1, keepdims=True).clip(min=1)
    return (role_time / tot).round(4).tolist()


def run_engine(seed: int, policies: Path, out: Path, condition: str = "engine") -> dict:
    """The twin `condition` of seed's run; its trace in out/<condition>.npz."""
    w = twin_worlds("lab", team_size(policies), seed, "qlearn", str(policies), False, MAX_ITERATIONS,
                    camera_model=TWIN_CAMERA[condition])
    t = Trace.new(source=condition, seed=seed)
    t0 = time.perf_counter()
    digest = run_twin(w, t)
    t.save(out / f"{condition}.npz")
    c = w.counters(0)
    return {"cleared": c["cleared"], "iterations": c["iterations"], "end": w.end_reason(0), "digest": digest,
            "role_shares": _shares(w.role_time(0)), "deaths": c["deaths"], "intercepts": c["intercepts"],
            "repairs": c["repairs"], "wall_s": round(time.perf_counter() - t0, 2)}


def run_graph(condition: str, seed: int, policies: Path, out: Path, engine_trace: Path, composed: bool,
              domain: int | None = None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_LOCALHOST_ONLY", None)
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    n = team_size(policies)
    cmd = ["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", str(n), "--policy", str(policies),
           "--learning", "false", "--mode", "lockstep", "--seed", str(seed), "--max-iterations", str(MAX_ITERATIONS),
           "--lockstep-timeout", "20", "--time-limit", "3600", "--exit-on-finish", "--out", str(out),
           "--trace", str(out / "trace.npz"), *(["--composed"] if composed else []), *GRAPH_ARGS[condition]]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{condition} seed {seed}: sim.sh failed ({proc.returncode}):\n{proc.stdout[-3000:]}")
    s = json.loads((out / "summary.json").read_text())
    d = first_divergence(load_trace(engine_trace), load_trace(out / "trace.npz"))
    row = {"cleared": s["cleared"], "iterations": s["iterations"], "end": s["end"], "digest": s["state_digest"],
           "role_shares": [[s["role_shares"][f"robot{i}"][r] for r in ("FORAGER", "SOLDIER", "MECHANIC")]
                           for i in range(1, n + 1)],
           "deaths": s["deaths"], "intercepts": s["intercepts"], "repairs": s["repairs"],
           "lockstep_timeouts": s["lockstep_timeouts"], "equal_to_engine": d is None,
           "first_divergence": None if d is None else d.iteration,
           "divergence": None if d is None else str(d), "wall_s": round(time.perf_counter() - t0, 2)}
    z = np.load(triggers_path(out / "trace.npz"))
    row["trigger_counts"] = trigger_counts(z["geometric"], z["robot"])
    if "camera_sensor" in z:            # the camera sensor of world_sim's camera model, same world states
        row["sensor_trigger_counts"] = trigger_counts(z["camera_sensor"], z["robot"])
    return row


def trigger_counts(geometric: np.ndarray, robot: np.ndarray) -> dict[str, list[int]]:
    """Per trigger [TP, FP, FN, TN] of the robots' triggers against the geometric ones, over
    every (iteration, live robot) both have."""
    ok = (geometric != UNKNOWN) & (robot != UNKNOWN)
    g, r = geometric[ok], robot[ok]
    out = {}
    for name, bit in zip(TRIGGERS, BITS):
        gt, rt = (g & bit) > 0, (r & bit) > 0
        out[name] = [int((gt & rt).sum()), int((~gt & rt).sum()), int((gt & ~rt).sum()), int((~gt & ~rt).sum())]
    return out


def load_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


CAMERA_CONDITIONS = ("graph_camera", "graph_real_camera")
ROW_VISION = "vision:lab"      # a graph camera row's vision: the camera path on the lab's scenes, where it ran
SENSOR_CONDITIONS = ("engine_camera", "engine_real_camera")


def current(rows: list[dict], policies: Path) -> list[dict]:
    """The rows of these policies, this engine and, through a camera, today's behaviour of
    its camera path (graph runs) and camera sensor (twins) (version.same_camera); the last
    row of a (condition, seed) wins."""
    version = {"policies": policy_version(policies), "engine_version": engine_version("lab")}
    keep = {}
    for r in rows:
        if r["policies"] == version["policies"] and r["engine_version"] == version["engine_version"] and \
                (r["condition"] not in CAMERA_CONDITIONS or
                 same_camera(ROW_VISION, camera_of(r["condition"]), r.get("vision_version"))) and \
                (r["condition"] not in SENSOR_CONDITIONS or
                 same_camera("sensor", camera_of(r["condition"]), r.get("sensor_version"))):
            keep[(r["condition"], r["seed"])] = r
    return list(keep.values())


def camera_versions(condition: str) -> dict:
    """The versions a condition's row is made with: a graph camera run's camera path, and
    the camera sensor of its twin (its own, for a twin)."""
    camera = camera_of(condition)
    if camera is None:
        return {}
    out = {"vision_version": vision_version(camera, "lab")} if condition in CAMERA_CONDITIONS else {}
    return dict(out, sensor_version=sensor_version(camera))


def camera_of(condition: str) -> str | None:
    """The camera a condition sees through (its twin's camera sensor's, for a graph run)."""
    return TWIN_CAMERA.get(condition) or TWIN_CAMERA.get(TWINS.get(condition, ""))


def _one(cond: str, seed: int, out: Path, policies: Path, composed: bool, domains: queue.Queue,
         twin_lock: threading.Lock) -> dict:
    """One (condition, seed) run; a graph run takes a free ROS domain for its time."""
    d = out / f"seed{seed:02d}"
    d.mkdir(parents=True, exist_ok=True)
    if cond.startswith("engine"):
        return run_engine(seed, policies, d, cond)
    twin = TWINS[cond]
    with twin_lock:
        if not (d / f"{twin}.npz").exists():
            run_engine(seed, policies, d, twin)          # the trace the graph run is compared with
    domain = domains.get()
    try:
        return run_graph(cond, seed, policies, d / cond, d / f"{twin}.npz", composed, domain)
    finally:
        domains.put(domain)


def run(out: Path, seeds: list[int], conditions: list[str], policies: Path, composed: bool, jobs: int = 1) -> None:
    from concurrent.futures import ThreadPoolExecutor
    out.mkdir(parents=True, exist_ok=True)
    runs = out / "runs.jsonl"
    version = {"policies": policy_version(policies), "engine_version": engine_version("lab")}
    done = {(r["condition"], r["seed"]) for r in current(load_rows(runs), policies)}
    todo = [(c, s) for s in seeds for c in conditions if (c, s) not in done]
    print(f"transfer: {len(seeds)} seeds x {len(conditions)} conditions, {len(done)} rows kept, {len(todo)} to run "
          f"(policies {version['policies']}, engine {version['engine_version']}, {jobs} at once)", flush=True)
    t0 = time.perf_counter()
    domains: queue.Queue = queue.Queue()
    first = int(os.environ.get("ROS_DOMAIN_ID") or FIRST_DOMAIN)
    for j in range(max(1, jobs)):
        domains.put(first + j)
    lock = threading.Lock()
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        rows = pool.map(lambda t: _one(*t, out, policies, composed, domains, lock), todo)
        for n, ((cond, seed), row) in enumerate(zip(todo, rows)):
            row = {"condition": cond, "seed": seed, **version, **camera_versions(cond), **row}
            with open(runs, "a") as f:          # in task order, whatever order the runs end in
                f.write(json.dumps(row) + "\n")
            el = time.perf_counter() - t0
            print(f"[{n + 1}/{len(todo)}] {cond} seed {seed}: {row['end']} after {row['iterations']} iterations"
                  + (", equal to its twin" if row.get("equal_to_engine") else
                     f", parts from its twin at {row['first_divergence']}" if cond.startswith("graph") else "")
                  + f" ({row['wall_s']:.0f} s; {el / 60:.1f} min so far)", flush=True)


def summarise(rows: list[dict]) -> dict:
    """Per condition: its numbers and, for a graph condition, against its twin (TWINS) on
    the seeds both have, the verdict of the rule (docs/REPRODUCTION.md): graph_geometric
    transfers when it is its twin on every seed; a camera condition when its clear-rate
    difference's 95 % interval lies inside +-CLEAR_POINTS, every role share within
    SHARE_POINTS and every trigger's recall against the camera sensor >= MIN_RECALL."""
    by = {c: {r["seed"]: r for r in rows if r["condition"] == c} for c in CONDITIONS}
    out = {}
    for c in CONDITIONS:
        twin = by.get(TWINS.get(c, ""), {})
        seeds = sorted(set(by[c]) & set(twin)) if c in TWINS else sorted(by[c])
        if len(seeds) < 2:
            continue
        rs = [by[c][s] for s in seeds]
        k = sum(r["cleared"] for r in rs)
        lo, hi = wilson(k, len(rs))
        res = {"seeds": len(seeds), "cleared": k, "wilson95": [lo, hi],
               "shares": np.mean([r["role_shares"] for r in rs], axis=0).tolist()}
        if c in TWINS:
            res |= {"twin": TWINS[c], **_against_twin(c, rs, [twin[s] for s in seeds])}
        out[c] = res
    return out


def _against_twin(c: str, rs: list[dict], es: list[dict]) -> dict:
    dd = paired_difference([float(r["cleared"]) for r in rs], [float(e["cleared"]) for e in es])
    ratio = paired_ratio([max(1, r["iterations"]) for r in rs], [max(1, e["iterations"]) for e in es])
    eshare = np.mean([e["role_shares"] for e in es], axis=0)
    gap = float(np.max(np.abs(np.mean([r["role_shares"] for r in rs], axis=0) - eshare)) * 100.0)
    div = [r["first_divergence"] if r["first_divergence"] is not None else r["iterations"] for r in rs]
    res = {"clear_difference": list(dd), "iterations_ratio": list(ratio), "share_gap_points": gap,
           "equal": sum(bool(r["equal_to_engine"]) for r in rs), "median_divergence": float(np.median(div)),
           "lockstep_timeouts": sum(int(r["lockstep_timeouts"] or 0) for r in rs),
           "triggers": _precision_recall(rs, "trigger_counts")}
    if c == "graph_geometric":
        res["transfers"] = res["equal"] == len(rs)
        return res
    sensor = _precision_recall(rs, "sensor_trigger_counts") if all("sensor_trigger_counts" in r for r in rs) else None
    recall_ok = sensor is not None and all((v["recall"] or 0.0) >= MIN_RECALL for v in sensor.values())
    inside = -CLEAR_POINTS <= 100 * dd[1] and 100 * dd[2] <= CLEAR_POINTS
    return res | {"sensor_triggers": sensor, "transfers": bool(inside and gap <= SHARE_POINTS and recall_ok)}


def _precision_recall(rs: list[dict], field: str) -> dict:
    counts = {t: np.sum([r[field][t] for r in rs], axis=0).tolist() for t in TRIGGERS}
    return {t: {"precision": _ratio(v[0], v[0] + v[1]), "recall": _ratio(v[0], v[0] + v[2])}
            for t, v in counts.items()}


def _ratio(a: int, b: int) -> float | None:
    return a / b if b else None


def table(summary: dict) -> str:
    def pct(v): return "—" if v is None else f"{100 * v:.1f}"
    robots = max(len(r["shares"]) for r in summary.values()) if summary else 2
    lines = ["| condition | cleared (Wilson 95 %) | clear rate − twin (95 %) | iterations / twin (95 %) | "
             + "".join(f"robot{i + 1} F/S/M % | " for i in range(robots))
             + "share gap | = twin | median first divergence | transfers |",
             "|---|---|---|---|" + "---|" * robots + "---|---|---|---|"]
    for c, r in summary.items():
        sh = " | ".join(" / ".join(f"{100 * v:.0f}" for v in robot) for robot in r["shares"])
        head = f"| {c} | {r['cleared']}/{r['seeds']} ({100 * r['wilson95'][0]:.0f}–{100 * r['wilson95'][1]:.0f} %) "
        if "twin" not in r:
            lines.append(head + f"| — | — | {sh} | — | — | — | — |")
            continue
        d, q = r["clear_difference"], r["iterations_ratio"]
        lines.append(head + f"| {100 * d[0]:+.0f} pts [{100 * d[1]:+.0f}, {100 * d[2]:+.0f}] (− {r['twin']}) "
                     f"| {q[0]:.2f} [{q[1]:.2f}, {q[2]:.2f}] | {sh} | {r['share_gap_points']:.1f} pts "
                     f"| {r['equal']}/{r['seeds']} | {r['median_divergence']:.0f} "
                     f"| **{'yes' if r['transfers'] else 'no'}** |")
    for field, what in (("sensor_triggers", "the camera sensor's (the twin's sensor)"), ("triggers", "the geometric ones")):
        conds = [c for c, r in summary.items() if r.get(field)]
        if not conds:
            continue
        lines += ["", f"The robots' triggers against {what} in the same world states (precision / recall, %, "
                  "over every iteration and live robot):", "",
                  "| condition | " + " | ".join(TRIGGERS) + " |", "|---|" + "---|" * len(TRIGGERS)]
        lines += [f"| {c} | " + " | ".join(f"{pct(summary[c][field][t]['precision'])} / "
                                          f"{pct(summary[c][field][t]['recall'])}" for t in TRIGGERS) + " |"
                  for c in conds]
    return "\n".join(lines)


def compare_pairs(rows_a: list[dict], rows_b: list[dict], condition: str) -> dict:
    """Two pairs in one condition on the same seeds: cleared of each, and the paired
    difference of clear rates b - a (bootstrap 95 %); `better` = its interval above 0."""
    a = {r["seed"]: r for r in rows_a if r["condition"] == condition}
    b = {r["seed"]: r for r in rows_b if r["condition"] == condition}
    seeds = sorted(set(a) & set(b))
    if len(seeds) < 2:
        raise ValueError(f"fewer than 2 common seeds in {condition}")
    d = paired_difference([float(b[s]["cleared"]) for s in seeds], [float(a[s]["cleared"]) for s in seeds])
    return {"condition": condition, "seeds": len(seeds), "cleared_a": sum(a[s]["cleared"] for s in seeds),
            "cleared_b": sum(b[s]["cleared"] for s in seeds), "difference": list(d), "better": bool(d[1] > 0.0)}


def judge_teams(comparisons: list[dict]) -> str:
    """C8 (docs/REPRODUCTION.md, written before the run) from compare_pairs of each larger
    team against the pair (b = the team, a = the pair), in every condition: supported when
    every interval lies above 0, contradicted when one lies entirely below 0."""
    if any(c["difference"][2] < 0.0 for c in comparisons):
        return "contradicted"
    return "supported" if comparisons and all(c["better"] for c in comparisons) else "not decided"


def teams_table(base: tuple[str, str], teams: list[tuple[str, str, str]], conditions: list[str]) -> str:
    """The C8 table: per team (label, rows folder, policies) and condition, the pair's and
    the team's clears on the seeds both have and the paired difference, then the verdict."""
    pair = current(load_rows(Path(base[0]) / "runs.jsonl"), Path(base[1]))
    lines = ["| team | condition | seeds | pair cleared | team cleared | team − pair (95 %) |", "|---|---|---|---|---|---|"]
    comparisons, missing = [], False
    for label, folder, policies in teams:
        rows = current(load_rows(Path(folder) / "runs.jsonl"), Path(policies))
        for cond in conditions:
            try:
                c = compare_pairs(pair, rows, cond)
            except ValueError:                   # not run yet: the claim cannot be supported
                lines.append(f"| {label} | {cond} | 0 | — | — | not run |")
                missing = True
                continue
            comparisons.append(c)
            d = c["difference"]
            lines.append(f"| {label} | {cond} | {c['seeds']} | {c['cleared_a']} | {c['cleared_b']} | "
                         f"{100 * d[0]:+.0f} pts [{100 * d[1]:+.0f}, {100 * d[2]:+.0f}] |")
    seeds = min((c["seeds"] for c in comparisons), default=0)
    verdict = judge_teams(comparisons)
    if missing and verdict == "supported":
        verdict = "not decided"
    of_100 = " of the rule's 100" if seeds < 100 else ""
    not_run = ", a condition not run" if missing else ""
    lines += ["", f"C8 ({seeds} seeds{of_100}{not_run}): **{verdict}**"]
    return "\n".join(lines)


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-", 1)
        return list(range(int(a), int(b) + 1))
    return [int(x) for x in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="transfer", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run (or resume) the conditions")
    r.add_argument("--out", default="results/transfer")
    r.add_argument("--seeds", default="1-30", help="'1-30' or '1,4,7'")
    r.add_argument("--conditions", default="engine,graph_geometric,engine_camera,graph_camera,engine_real_camera,"
                                           "graph_real_camera")
    r.add_argument("--policies", default=str(ROOT / "policies"))
    r.add_argument("--separate", action="store_true", help="four processes per robot (default: --composed)")
    r.add_argument("--jobs", type=int, default=1, help="graph runs at once, each on its own ROS domain")
    p = sub.add_parser("report", help="the table and verdicts; --write-doc puts them into a markdown file")
    p.add_argument("--out", default="results/transfer")
    p.add_argument("--write-doc", default=None)
    p.add_argument("--policies", default=str(ROOT / "policies"), help="report the rows of these policies")
    p.add_argument("--section", default="transfer", help="the marked section of --write-doc (<!-- NAME:begin -->)")
    c = sub.add_parser("compare", help="two pairs in one condition: the paired difference of clear rates")
    c.add_argument("--a", required=True, help="runs folder of pair A (e.g. results/transfer)")
    c.add_argument("--a-policies", default=str(ROOT / "policies"))
    c.add_argument("--b", required=True, help="runs folder of pair B")
    c.add_argument("--b-policies", required=True)
    c.add_argument("--condition", default="graph_camera", choices=CONDITIONS)
    c.add_argument("--write-doc", default=None, help="also put the line into this markdown file's --section")
    c.add_argument("--section", default="camera_pair_compare")
    t = sub.add_parser("teams", help="C8: larger teams against the pair, each condition on the same seeds")
    t.add_argument("--pair", required=True, metavar="ROWS:POLICIES", help="the pair's runs folder and policies")
    t.add_argument("--team", action="append", required=True, metavar="LABEL=ROWS:POLICIES")
    t.add_argument("--conditions", default="engine_camera,graph_camera")
    t.add_argument("--write-doc", default=None)
    t.add_argument("--section", default="c8")
    a = ap.parse_args(argv)
    if a.cmd == "teams":
        try:
            base = tuple(a.pair.split(":", 1))
            teams = [(lab, *rest.split(":", 1)) for lab, rest in (x.split("=", 1) for x in a.team)]
            if len(base) != 2 or any(len(x) != 3 for x in teams):
                raise ValueError
        except ValueError:
            print("transfer teams: --pair ROWS:POLICIES and --team LABEL=ROWS:POLICIES expected", file=sys.stderr)
            return 2
        text = teams_table(base, teams, a.conditions.split(","))   # type: ignore[arg-type]
        print(text)
        if a.write_doc:
            replace_section(a.write_doc, a.section, text)
        return 0
    if a.cmd == "compare":
        try:
            res = compare_pairs(current(load_rows(Path(a.a) / "runs.jsonl"), Path(a.a_policies)),
                                current(load_rows(Path(a.b) / "runs.jsonl"), Path(a.b_policies)), a.condition)
        except ValueError as e:
            print(f"transfer compare: {e}", file=sys.stderr)
            return 2
        d = res["difference"]
        line = (f"{a.condition}, {res['seeds']} seeds: A ({a.a_policies}) cleared {res['cleared_a']}, B "
                f"({a.b_policies}) cleared {res['cleared_b']}; B - A {100 * d[0]:+.0f} points "
                f"[{100 * d[1]:+.0f}, {100 * d[2]:+.0f}]; B clears more often: {'yes' if res['better'] else 'no'}")
        print(line)
        if a.write_doc:
            replace_section(a.write_doc, a.section, f"`transfer compare`: {line}")
        return 0
    if a.cmd == "run":
        conds = a.conditions.split(",")
        bad = [c for c in conds if c not in CONDITIONS]
        if bad:
            print(f"transfer: unknown condition {bad[0]!r} (expected {', '.join(CONDITIONS)})", file=sys.stderr)
            return 2
        if a.jobs < 1:
            print(f"transfer: --jobs must be at least 1, got {a.jobs}", file=sys.stderr)
            return 2
        run(Path(a.out), _seeds(a.seeds), conds, Path(a.policies), not a.separate, a.jobs)
        return 0
    every = load_rows(Path(a.out) / "runs.jsonl")
    rows = current(every, Path(a.policies))
    if not rows:
        print(f"transfer: no runs of these policies, engine and vision in {a.out}", file=sys.stderr)
        return 2
    if len(rows) < len(every):
        print(f"transfer: {len(every) - len(rows)} older rows left out (other policies, engine or vision, "
              "or a rerun of the same condition and seed)", file=sys.stderr)
    s = summarise(rows)
    text = table(s)
    publish(a.out, s, text, a.write_doc, a.section)
    return 0


if __name__ == "__main__":
    sys.exit(main())
