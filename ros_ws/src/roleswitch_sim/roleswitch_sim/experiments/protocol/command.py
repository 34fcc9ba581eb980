"""experiments: the reproduction protocol of docs/REPRODUCTION.md with the fast engine.

    ros2 run roleswitch_sim experiments {teams,tune,tuned,sweep,enemy,policy,all,report,cost}
        [--maps 1,2,...] [--worlds N] [--training-trials N] [--seed S] [--out DIR]
        [--workers N] [--scheduler ADDRESS] [--quick] [--policies DIR] [--write-doc MD]

`report` prints the results section of docs/REPRODUCTION.md (claims judged by their
pre-written rules, tables with intervals) from the runs in --out; with --write-doc it
replaces that section of a markdown file. `cost` prints where the core-minutes of the runs
in --out went, by experiment (tuning: by stage) and map. Writes into --out: runs.jsonl (one JSON object
per evaluated run, training curves included), summary.csv, the plots (forest.png,
curves.png, fig5_teams.png, fig6_tuned.png, fig7_sweep.png, enemy.png), tune_best.json
and policy_shares.txt. Re-running with the same --out resumes: finished runs are not redone.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import sys
import time
from pathlib import Path

from roleswitch_robot.files import atomic_path

from ...world.maps import MapError, load_map
from . import choices, claims, grid, plots, report, tune_selection
from .pool import LocalPool, ensure_engine
from .runner import RunStore, execute, task_hash
from .task import SENSORS

SUBCOMMANDS = ("teams", "tune", "tuned", "sweep", "enemy", "curves", "policy", "all", "report", "cost")
FULL = {"worlds": 30, "training_trials": 30}
QUICK = {"worlds": 3, "training_trials": 2, "maps": ("map3", "map4"), "max_iterations": 200_000,
         "tune_worlds": (2, 3, 4), "sweep_worlds": 2, "sweep_training": 1, "enemy_worlds": 2, "enemy_training": 1,
         "policy_trainings": 4, "enemy_maps": ("map4",), "curve_trials": 3}
RESULTS_BEGIN, RESULTS_END = "<!-- results:begin -->", "<!-- results:end -->"
# the experiments that are a list of tasks and nothing more: subcommand -> (tasks of a plan, progress label)
PLAIN = {"teams": (grid.teams_tasks, "teams (Fig. 5)"), "sweep": (grid.sweep_tasks, "sweep (Fig. 7, team sizes)"),
         "enemy": (grid.enemy_tasks, "enemy study"), "curves": (grid.curves_tasks, "learning curves")}


def _maps(text: str | None, default: tuple[str, ...]) -> tuple[str, ...]:
    if not text:
        return default
    out = []
    for m in text.split(","):
        m = m.strip()
        name = f"map{m}" if m.isdigit() else m
        try:
            load_map(name)
        except MapError as e:
            raise SystemExit(f"experiments: --maps: {e}") from None
        out.append(name)
    return tuple(out)


def _positive(name: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < (0 if name == "--training-trials" else 1):
            raise argparse.ArgumentTypeError(f"{name} must be >= {0 if name == '--training-trials' else 1}, got {v}")
        return v
    return parse


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="experiments", description=__doc__.split("\n")[0])
    ap.add_argument("command", choices=SUBCOMMANDS)
    ap.add_argument("--maps", default=None, help="comma-separated map names or numbers (default: maps 1-7; "
                    "policy: lab,map1)")
    ap.add_argument("--worlds", "--trials", dest="worlds", type=_positive("--worlds"), default=None,
                    help=f"evaluation worlds per Figure 5/6 cell (default {FULL['worlds']}, quick {QUICK['worlds']}); "
                         "the other experiments' sizes are fixed by the protocol (docs/REPRODUCTION.md)")
    ap.add_argument("--training-trials", type=_positive("--training-trials"), default=None,
                    help=f"trials a Q-learning team trains before its evaluated run (default "
                         f"{FULL['training_trials']}, quick {QUICK['training_trials']})")
    ap.add_argument("--seed", type=int, default=2003)
    ap.add_argument("--choice", default=None, metavar="NAME=VALUE",
                    help="run under one of the open choices' written alternatives (experiments.choices, e.g. "
                         "visited_map=literal: AVOID_PAST without the searching-stall fix); its rows carry that engine's version")
    ap.add_argument("--sensor", choices=SENSORS, default="all_round",
                    help="policy: the robots' sensor in training (camera: the node graph's field of view and "
                         "sonars; default all_round, the paper's simulations)")
    ap.add_argument("--team-size", type=_positive("--team-size"), default=2,
                    help="policy: the robots in the trained team (default 2, §7's pair)")
    ap.add_argument("--out", default="results", help="output directory (resumes if it holds runs)")
    ap.add_argument("--workers", type=_positive("--workers"), default=os.cpu_count() or 1,
                    help="local worker processes (default: all cores)")
    ap.add_argument("--scheduler", default=None, help="address of a Dask scheduler (default: a local process pool)")
    ap.add_argument("--quick", action="store_true", help="smoke-sized: few maps, trials and iterations")
    ap.add_argument("--write-doc", default=None, metavar="MD",
                    help="report: replace the results section of this markdown file (between "
                         f"{RESULTS_BEGIN} and {RESULTS_END}) instead of printing it")
    ap.add_argument("--policies", default=None,
                    help="where `policy` writes policy files (default: OUT/policies; the shipped ones: "
                         "--policies policies)")
    return ap


def _progress(total: int, desc: str):
    try:
        from tqdm import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(total=total, unit="run", desc=desc, file=sys.stderr, dynamic_ncols=True)
    return bar.update, bar.close


def _run(tasks, store: RunStore, a, desc: str, pool=None, earlier=()) -> None:
    todo = [t for t in tasks if not store.done(t)]
    skipped = len(tasks) - len(todo)
    if skipped and todo:
        print(f"{desc}: {skipped} of {len(tasks)} configurations already in {store.path}, resuming", flush=True)
    elif skipped:
        print(f"{desc}: all {len(tasks)} configurations already in {store.path}", flush=True)
    if not todo:
        return
    if not a.scheduler:
        ensure_engine()      # before the progress bar: a cold compile says so and takes a while
    update, close = _progress(sum(t.trials for t in todo), desc)
    try:
        execute(todo, store, workers=a.workers, scheduler=a.scheduler, progress=update, pool=pool, earlier=earlier)
    finally:
        close()


def _write_json(path: Path, doc) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=2) + "\n")


def run_policy(plan: grid.Plan, maps: tuple[str, ...], store: RunStore, out: Path, pol_dir: Path, a) -> str:
    """§7: run the 2-robot trainings, write one pair of policy files per map (lab: the
    best-documented specialised training, with the evidence in its provenance)."""
    from roleswitch_robot.core.policy import load_policy

    from .policies import choose_pair, format_share_table, pair_folder, share_table, write_policies
    from .task import run_task, sensor_provenance
    texts = []
    for task in grid.policy_tasks(plan, maps, a.sensor, a.team_size):
        if task.training_trials == 0:           # the random-table baseline: rows only
            _run([task], store, a, f"policy baseline ({task.map})")
            continue
        folder = pair_folder(pol_dir, task.map, task.sensor)     # this sensor's pair, not one shipped for another
        files = [folder / f"{task.map}_robot{i + 1}.yaml" for i in range(task.team_size)]
        if store.done(task) and all(f.exists() for f in files):
            qs = [load_policy(f)[0] for f in files]
            rows = store.rows_of(task)
        else:
            ensure_engine()
            rows, worlds = run_task(task, return_worlds=True)
            b, evidence = choose_pair(rows, store.rows + rows)
            qs = list(worlds.q_tables()[b])
            greedy = next(r for r in rows if r["mode"] == "greedy" and r["trial"] == b)
            prov = {"seed": task.seed, "world": greedy["world"], "trials": task.training_trials,
                    "training_trials": task.training_trials,
                    "learning_rate": task.learning_rate, "learning_rate_decay": task.learning_rate_decay,
                    "exploration_rate": task.exploration_rate, "exploration_decay": task.exploration_decay,
                    "discount": 0.8, "reward_fn": task.reward_fn,
                    "command": f"experiments policy --maps {task.map} --training-trials {task.training_trials} "
                               f"--seed {task.seed}" + (f" --team-size {task.team_size}" if task.team_size != 2
                                                        else ""),
                    **sensor_provenance(task.sensor),
                    "greedy_iterations": greedy["iterations"], "greedy_role_shares": greedy["role_shares"],
                    "visited_states": [v.count("1") for v in greedy["visited"]]} | evidence
            for f in write_policies(pol_dir, task.map, qs, prov):
                print(f"policy: {f}")
            store.add(task, rows)
        greedy = [r for r in rows if r.get("mode") == "greedy"]
        texts.append(format_share_table(task.map, share_table(qs), greedy, len(greedy)))
    text = "\n\n".join(texts) + "\n"
    with atomic_path(out / "policy_shares.txt") as tmp:
        tmp.write_text(text)
    return text


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt    # SIGTERM ends a run like Ctrl-C: workers stopped, finished runs kept


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    a = ap.parse_args(argv)
    choice = None
    if a.choice is not None:
        try:
            choice = choices.parse(a.choice)
        except ValueError as e:
            ap.error(f"--choice {e}")
    return _main(a, choice)


def _main(a, choice: tuple | None) -> int:
    signal.signal(signal.SIGTERM, _interrupt)
    base = QUICK if a.quick else FULL
    worlds = a.worlds or base["worlds"]
    training = a.training_trials if a.training_trials is not None else base["training_trials"]
    maps = _maps(a.maps, QUICK["maps"] if a.quick else grid.PAPER_MAPS)
    sizes = {k: base[k] for k in ("tune_worlds", "sweep_worlds", "sweep_training", "enemy_worlds", "enemy_training",
                                  "policy_trainings", "enemy_maps", "curve_trials") if k in base}
    plan = grid.Plan(maps, worlds, training, a.seed, base.get("max_iterations", 1_000_000), a.quick, **sizes,
                     choice=choice)
    out = Path(a.out)
    if a.command in ("report", "cost") and not (out / "runs.jsonl").exists():
        raise SystemExit(f"experiments {a.command}: no {out / 'runs.jsonl'}; run an experiment first")
    if a.command == "cost":
        print("\n".join(report.cost_by_map_markdown(RunStore(out).rows)))
        return 0
    if a.command == "report":        # the results section of docs/REPRODUCTION.md from what --out holds
        best = json.loads((out / "tune_best.json").read_text()) if (out / "tune_best.json").exists() else None
        text = report.results_markdown(RunStore(out).rows, _cells(best))
        if a.write_doc:
            write_results(Path(a.write_doc), text)
            print(f"experiments report: results written into {a.write_doc}")
        else:
            print(text, end="")
        return 0
    store = RunStore(out)
    t0 = time.perf_counter()
    cmds = ("teams", "tune", "sweep", "enemy", "curves", "policy") if a.command == "all" else (a.command,)  # tune: + tuned
    print(f"experiments {a.command}: maps {','.join(maps)}, {worlds} evaluation worlds per cell, "
          f"{training} training trials, seed {a.seed}, out {out}"
          + (f", scheduler {a.scheduler}" if a.scheduler else f", {a.workers} workers"), flush=True)
    policy_text = ""
    planned: set[str] = set()      # the tasks of this invocation: outputs use only their runs
    pool = LocalPool(a.workers) if (a.workers > 1 and not a.scheduler) else None
    try:
        for cmd in cmds:
            if cmd in ("tune", "tuned"):
                best = tune(plan, store, a, pool, planned)
                _write_json(out / "tune_best.json", {m: dict(zip(CELL_NAMES, v)) for m, v in best.items()})
                if cmd == "tuned" or a.command == "all":
                    tasks = grid.tuned_tasks(plan, best)
                    planned |= {task_hash(t) for t in tasks}
                    _run(tasks, store, a, "tuned (Fig. 6)", pool)
            elif cmd in PLAIN:
                make, desc = PLAIN[cmd]
                tasks = make(plan)
                planned |= {task_hash(t) for t in tasks}
                _run(tasks, store, a, desc, pool)
            elif cmd == "policy":
                pmaps = _maps(a.maps, ("lab", "map1")) if a.command == "policy" else ("lab", maps[0])
                pol_dir = Path(a.policies) if a.policies else out / "policies"
                pplan = dataclasses.replace(plan, maps=pmaps)
                planned |= {task_hash(t) for t in grid.policy_tasks(pplan, pmaps, a.sensor, a.team_size)}
                policy_text = run_policy(pplan, pmaps, store, out, pol_dir, a)
            print(f"experiments: {cmd}{' + tuned' if cmd == 'tune' and a.command == 'all' else ''} done at "
                  f"{time.perf_counter() - t0:.0f} s", flush=True)
    except KeyboardInterrupt:
        print(f"\nexperiments: interrupted; finished runs are in {store.path} (re-run the same command to resume)",
              file=sys.stderr)
        return 130
    finally:
        if pool is not None:
            pool.stop()          # do not leave workers computing
    store.canonicalise()
    print(finish(store, out, policy_text, planned))
    print(f"wall {time.perf_counter() - t0:.1f} s; outputs in {out.resolve()}")
    return 0


CELL_NAMES = grid.Cell._fields


def _cells(best: dict | None) -> dict | None:
    return None if best is None else {m: grid.Cell(**{k: v[k] for k in CELL_NAMES}) for m, v in best.items()}


def tune(plan: grid.Plan, store: RunStore, a, pool, planned: set[str]) -> dict[str, grid.Cell]:
    """Staged tuning: stage 1 over every cell on a few tuning worlds; the best
    STAGE2_CELLS of each map (quick: 1) and the paper's cell on more; stage 2's best two
    (the finalists) on more again; the best of stage 3 (tune_selection.finalists_verdict says
    whether it separates from the runner-up)."""
    s1 = grid.tune_tasks(plan, 1)
    _run(s1, store, a, "tune stage 1 (Table 2)", pool)
    planned |= {task_hash(t) for t in s1}
    rows = store.rows_in(planned)
    k = 1 if plan.quick else grid.STAGE2_CELLS
    top = {m: [c for c, _, _ in tune_selection.tune_scores(rows, m, "stage1")[:k]] for m in plan.maps}
    s2 = grid.tune_tasks(plan, 2, top)
    _run(s2, store, a, "tune stage 2", pool, earlier=s1)      # a stage's first worlds are the stage before's
    planned |= {task_hash(t) for t in s2}
    rows = store.rows_in(planned)
    finalists = {m: [c for c, _, _ in tune_selection.tune_scores(rows, m, "stage2")[:grid.STAGE3_CELLS]] for m in plan.maps}
    s3 = grid.tune_tasks(plan, 3, finalists)
    _run(s3, store, a, "tune stage 3 (the finalists)", pool, earlier=s1 + s2)
    planned |= {task_hash(t) for t in s3}
    rows = store.rows_in(planned)
    return {m: tune_selection.tune_scores(rows, m, "stage3")[0][0] for m in plan.maps}


def write_results(doc: Path, text: str) -> None:
    """Replace the text between the results markers of `doc` (atomically)."""
    src = doc.read_text()
    if RESULTS_BEGIN not in src or RESULTS_END not in src:
        raise SystemExit(f"experiments report: {doc} has no {RESULTS_BEGIN} ... {RESULTS_END} section")
    head, rest = src.split(RESULTS_BEGIN, 1)
    _, tail = rest.split(RESULTS_END, 1)
    with atomic_path(doc) as tmp:
        tmp.write_text(head + RESULTS_BEGIN + "\n" + text + RESULTS_END + tail)


def finish(store: RunStore, out: Path, policy_text: str = "", planned: set[str] | None = None) -> str:
    """summary.csv, the plots and the judged claims from the runs of this invocation's tasks
    (a dir may also hold runs of other grids); returns a text report."""
    rows = store.rows if planned is None else store.rows_in(planned)
    report.write_summary(report.summarise(rows), out / "summary.csv")
    lines = [f"summary: {out / 'summary.csv'} ({len(rows)} runs)"]
    lines += [f"plot: {p}" for p in plots.plots(rows, out)]
    for v in claims.judge(rows):
        lines.append(f"{v['claim']} {v['verdict']}: {v['text']} — {v['evidence']}")
    if policy_text:
        lines.append("\n" + policy_text)
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
