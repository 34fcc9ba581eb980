"""experiments: regenerate the paper's results (docs/PAPER.md §6-§7) with the fast engine.

    ros2 run roleswitch_sim experiments {teams,tune,tuned,sweep,policy,all}
        [--maps 1,2,...] [--trials N] [--training-trials N] [--seed S] [--out DIR]
        [--workers N] [--scheduler ADDRESS] [--quick] [--full-tune] [--policies DIR]

`report` prints the markdown tables of docs/REPRODUCTION.md from the runs in --out.
Writes into --out: runs.jsonl (one JSON object per evaluated run), summary.csv, the
plots fig5_teams.png / fig6_tuned.png / fig7_sweep.png, tune_best.json, sweep_fit.json and
policy_shares.txt. Re-running with the same --out resumes: finished runs are not redone.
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

from ..world.maps import MapError, load_map
from . import grid, report
from .runner import RunStore, ensure_engine, execute, local_pool, task_hash

SUBCOMMANDS = ("teams", "tune", "tuned", "sweep", "policy", "all", "report")
FULL = {"trials": 5, "training_trials": 5}
QUICK = {"trials": 2, "training_trials": 2, "maps": ("map3", "map4"), "max_iterations": 200_000}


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
    ap.add_argument("--trials", type=_positive("--trials"), default=None,
                    help=f"evaluated runs per configuration (default {FULL['trials']}, quick {QUICK['trials']})")
    ap.add_argument("--training-trials", type=_positive("--training-trials"), default=None,
                    help=f"trials a Q-learning team trains before its evaluated run (default "
                         f"{FULL['training_trials']}, quick {QUICK['training_trials']})")
    ap.add_argument("--seed", type=int, default=2003)
    ap.add_argument("--out", default="results", help="output directory (resumes if it holds runs)")
    ap.add_argument("--workers", type=_positive("--workers"), default=os.cpu_count() or 1,
                    help="local worker processes (default: all cores)")
    ap.add_argument("--scheduler", default=None, help="address of a Dask scheduler (default: a local process pool)")
    ap.add_argument("--quick", action="store_true", help="smoke-sized: few maps, trials and iterations")
    ap.add_argument("--full-tune", action="store_true",
                    help="tune over the full product of Table 2's values (32 cells per map, ~2.5x the tuning time)")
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


def _run(tasks, store: RunStore, a, desc: str, pool=None) -> None:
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
        execute(todo, store, workers=a.workers, scheduler=a.scheduler, progress=update, pool=pool)
    finally:
        close()


def _write_json(path: Path, doc) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=2) + "\n")


def run_policy(plan: grid.Plan, maps: tuple[str, ...], store: RunStore, out: Path, pol_dir: Path) -> str:
    from roleswitch_robot.core.policy import load_policy

    from .policies import format_share_table, share_table, write_policies
    from .task import run_task
    texts = []
    for task in grid.policy_tasks(plan, maps):
        files = [pol_dir / f"{task.map}_robot{i + 1}.yaml" for i in range(task.team_size)]
        if store.done(task) and all(f.exists() for f in files):
            qs = [load_policy(f)[0] for f in files]
        else:
            rows, worlds = run_task(task, return_worlds=True)
            qs = [worlds.Q[0, i].copy() for i in range(task.team_size)]
            prov = {"seed": task.seed, "trials": task.training_trials + 1, "learning_rate": task.learning_rate,
                    "exploration_rate": task.exploration_rate, "exploration_decay": task.exploration_decay,
                    "discount": 0.8, "reward_fn": task.reward_fn,
                    "command": f"experiments policy --maps {task.map} --training-trials {task.training_trials} "
                               f"--seed {task.seed}",
                    "evaluated_iterations": rows[0]["iterations"]}
            for f in write_policies(pol_dir, task.map, qs, prov):
                print(f"policy: {f}")
            store.add(task, rows)
        texts.append(format_share_table(task.map, share_table(qs)))
    text = "\n\n".join(texts) + "\n"
    with atomic_path(out / "policy_shares.txt") as tmp:
        tmp.write_text(text)
    return text


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt    # SIGTERM ends a run like Ctrl-C: workers stopped, finished runs kept


def main(argv: list[str] | None = None) -> int:
    a = parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    base = QUICK if a.quick else FULL
    trials = a.trials or base["trials"]
    training = a.training_trials if a.training_trials is not None else base["training_trials"]
    maps = _maps(a.maps, QUICK["maps"] if a.quick else grid.PAPER_MAPS)
    plan = grid.Plan(maps, trials, training, a.seed, base.get("max_iterations", 1_000_000), a.quick, a.full_tune)
    out = Path(a.out)
    if a.command == "report":        # the tables of docs/REPRODUCTION.md from what --out holds
        if not (out / "runs.jsonl").exists():
            raise SystemExit(f"experiments report: no {out / 'runs.jsonl'}; run an experiment first")
        print(report.markdown_tables(report.summarise(RunStore(out).rows)), end="")
        return 0
    store = RunStore(out)
    t0 = time.perf_counter()
    cmds = ("teams", "tune", "tuned", "sweep", "policy") if a.command == "all" else (a.command,)
    print(f"experiments {a.command}: maps {','.join(maps)}, {trials} evaluated runs per configuration, "
          f"{training} training trials, seed {a.seed}, out {out}"
          + (f", scheduler {a.scheduler}" if a.scheduler else f", {a.workers} workers"), flush=True)
    policy_text = ""
    planned: set[str] = set()      # the tasks of this invocation: outputs use only their runs
    pool = local_pool(a.workers) if (a.workers > 1 and not a.scheduler) else None
    try:
        for cmd in cmds:
            if cmd == "teams":
                tasks = grid.teams_tasks(plan)
                planned |= {task_hash(t) for t in tasks}
                _run(tasks, store, a, "teams (Fig. 5)", pool)
            elif cmd in ("tune", "tuned"):
                tune = grid.tune_tasks(plan)
                _run(tune, store, a, "tune (Table 2)", pool)
                planned |= {task_hash(t) for t in tune}
                best = report.best_tuning(report.summarise(_rows(store, planned)))
                _write_json(out / "tune_best.json", {m: dict(zip(("learning_rate", "exploration_rate",
                                                                    "exploration_decay"), v)) for m, v in best.items()})
                if cmd == "tuned":
                    tasks = grid.tuned_tasks(plan, best)
                    planned |= {task_hash(t) for t in tasks}
                    _run(tasks, store, a, "tuned (Fig. 6)", pool)
            elif cmd == "sweep":
                tasks = grid.sweep_tasks(plan)
                planned |= {task_hash(t) for t in tasks}
                _run(tasks, store, a, "sweep (Fig. 7)", pool)
            elif cmd == "policy":
                pmaps = _maps(a.maps, ("lab", "map1")) if a.command == "policy" else ("lab", maps[0])
                pol_dir = Path(a.policies) if a.policies else out / "policies"
                pplan = dataclasses.replace(plan, maps=pmaps)
                planned |= {task_hash(t) for t in grid.policy_tasks(pplan, pmaps)}
                policy_text = run_policy(pplan, pmaps, store, out, pol_dir)
    except KeyboardInterrupt:
        print(f"\nexperiments: interrupted; finished runs are in {store.path} (re-run the same command to resume)",
              file=sys.stderr)
        return 130
    finally:
        if pool is not None:
            for proc in list(getattr(pool, "_processes", {}).values()):   # do not leave workers computing
                proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
    store.canonicalise()
    print(finish(store, out, policy_text, planned))
    print(f"wall {time.perf_counter() - t0:.1f} s; outputs in {out.resolve()}")
    return 0


def _rows(store: RunStore, planned: set[str]) -> list[dict]:
    return [r for r in store.rows if r.get("task") in planned]


def finish(store: RunStore, out: Path, policy_text: str = "", planned: set[str] | None = None) -> str:
    """summary.csv, plots, the tuning table and the Figure 7 fit from the runs of this
    invocation's tasks (a dir may also hold runs of other grids); returns a text report."""
    rows = store.rows if planned is None else _rows(store, planned)
    summary = report.summarise(rows)
    report.write_summary(summary, out / "summary.csv")
    lines = [f"summary: {out / 'summary.csv'} ({len(rows)} runs)"]
    teams = [("heterogeneous 3/1/2", "het_3_1_2", None), ("heterogeneous 2/2/2", "het_2_2_2", None),
             ("homogeneous hand-coded", "homogeneous", None), ("Q-learning (untuned)", "qlearn", None)]
    for p in (report.bar_plot(summary, "teams", teams, "Figure 5: teams of 6", out / "fig5_teams.png"),
              report.bar_plot(summary, "tuned", [("homogeneous hand-coded", "homogeneous", None),
                                                 ("Q-learning, paper's Table 2", "qlearn_tuned", "paper"),
                                                 ("Q-learning, our tuning", "qlearn_tuned", "ours")],
                              "Figure 6: tuned Q-learning", out / "fig6_tuned.png")):
        if p:
            lines.append(f"plot: {p}")
    for exp in ("teams", "tuned"):
        cells = [s for s in summary if s["experiment"] == exp]
        if cells:
            lines.append(f"\n{exp}: mean iterations (cleared/runs)")
            for s in cells:
                label = s["team"] + (f" [{s['tag']}]" if s["tag"] else "")
                lines.append(f"  {s['map']:<5} {label:<22} {s['mean']:>11,.0f}  ({s['cleared']}/{s['runs']})")
    best = report.best_tuning(summary)
    if best:
        lines.append("\ntune: best (learning rate, exploration rate, exploration decay) per map; paper's Table 2")
        for m, v in best.items():
            lines.append(f"  {m:<5} ours {v}   paper {grid.PAPER_TUNED.get(m)}")
    xs, ys = report.sweep_points(summary)
    if len(set(xs)) >= 2:
        fit = report.fit_curve(xs, ys) if len(set(xs)) >= 3 else None
        p = report.sweep_plot(summary, fit, out / "fig7_sweep.png")
        lines.append(f"plot: {p}")
        if fit:
            _write_json(out / "sweep_fit.json", fit | {"paper": {"C": 99.6, "K": 10091, "M": -0.16, "Z": 1.1}})
            lines.append(f"\nsweep fit C*K^(Z*x^M): C={fit['C']:.4g} K={fit['K']:.4g} M={fit['M']:.3f} Z=1.1 "
                         f"(R^2 in log {fit['r2_log']:.3f}); paper C=99.6 K=10091 M=-0.16 Z=1.1")
    if policy_text:
        lines.append("\n" + policy_text)
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
