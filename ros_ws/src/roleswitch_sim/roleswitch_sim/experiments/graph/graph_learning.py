"""Learning on the node graph through the cameras, against the engine's band (the rule is
in docs/REPRODUCTION.md, "Learning on the graph", written before the run).

    rs_run roleswitch_sim graph_learning run --out results/graph_learning      # engine band + graph training
    rs_run roleswitch_sim graph_learning report --out results/graph_learning --write-doc docs/REPRODUCTION.md

`run`: the engine's twin of the graph's robots (camera field of view, sonar avoidance) on
the lab trains 2 robots from fresh tables for T trials in each of worlds 0..E-1 of seed 1
(trial t in episode t + 1, as sim.sh --trials does; a world's run depends on its seed and
world number only); then the node graph trains through rendered images (`sim.sh --trials
T`, lockstep, camera perception, blob_detector) in world 0 of seed 1, the engine's first.
Resumable: the engine's band is kept in engine.json (a band made with another camera
sensor version is computed again; `--engine-only` stops there); the graph's training
resumes from its checkpoints (sim.sh --resume). `report`: the curve of the graph
against the engine's pointwise 95 % band (plot), the rule's verdict.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from roleswitch_robot.files import atomic_path

from ...world.run import run_trials
from ..protocol.report import publish
from ..protocol.stats import wilson
from .engine_twin import twin_worlds

ROOT = Path(os.environ.get("ROLESWITCH_ROOT") or Path(__file__).resolve().parents[6])
TRIALS, ENGINE_WORLDS, GRAPH_SEED = 30, 50, 1
MAX_ITERATIONS = 15_000          # per trial, as the transfer runs
INSIDE_TRIALS = 27               # the rule: the graph's result inside the band on >= 27 of 30 trials
LATE = slice(20, 30)             # ... and its geometric mean over trials 21-30 inside the engine's band of those
BLOCK = 10                       # the camera sensor's rule (L): clear rates per block of 10 trials
SENSOR_MODELS = {"fov": None, "camera_ideal": "ideal", "camera_real": "real_camera"}   # --sensor: the band's


def engine_band(worlds: int, trials: int, seed: int = GRAPH_SEED, progress=print,
                camera_model: str | None = None) -> tuple[list[list[int]], list[list[bool]]]:
    """(results[w][t], cleared[w][t]) of trial t of the engine's training in world w of
    `seed` (world 0 is the graph's world), all worlds stepped at once (world.run.run_trials);
    camera_model: the twin senses with that camera's camera sensor (None: the field of view)."""
    w = twin_worlds("lab", 2, seed, "qlearn", learning=True, max_iterations=MAX_ITERATIONS, worlds=worlds,
                    camera_model=camera_model)
    cleared: list[list[bool]] = []
    out = np.array(run_trials(w, trials, cleared=cleared), np.int64).reshape(worlds, trials)
    progress(f"engine: {worlds} worlds x {trials} trials trained; median iterations per trial: "
             + ", ".join(str(int(m)) for m in np.median(out, axis=0)))
    return out.tolist(), cleared


def blocks(engine_cleared: list[list[bool]], graph_cleared: list[bool], size: int = BLOCK) -> list[dict]:
    """The rule by blocks (docs/REPRODUCTION.md, "What the camera sees", L): per block of
    `size` trials, the engine's pooled clear rate against the Wilson 95 % interval of the
    graph's k of `size` (a trial counts as cleared only if every mine was delivered)."""
    e, g = np.array(engine_cleared, bool), np.array(graph_cleared, bool)
    out = []
    for start in range(0, len(g), size):
        k, n = int(g[start:start + size].sum()), len(g[start:start + size])
        rate = float(e[:, start:start + size].mean())
        lo, hi = wilson(k, n)
        out.append({"trials": [start + 1, start + n], "graph_cleared": k, "of": n, "wilson95": [lo, hi],
                    "engine_rate": rate, "inside": bool(lo <= rate <= hi)})
    return out


def graph_training(out: Path, trials: int, seed: int) -> list[dict]:
    """sim.sh --trials through the cameras (resumes from its checkpoints); the curve's rows."""
    cmd = ["bash", str(ROOT / "scripts" / "sim.sh"), "--map", "lab", "--robots", "2", "--seed", str(seed),
           "--mode", "lockstep", "--composed", "--learning", "true", "--trials", str(trials),
           "--save", str(out / "tables"), "--max-iterations", str(MAX_ITERATIONS), "--lockstep-timeout", "20",
           "--exit-on-finish", "--out", str(out / "graph")]
    if (out / "tables" / "checkpoints").exists():
        cmd.append("--resume")
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"sim.sh failed ({proc.returncode}):\n{proc.stdout[-3000:]}")
    return json.loads((out / "graph" / "curve.json").read_text())


def verdict(engine: list[list[int]], graph: list[int]) -> dict:
    """The pre-registered rule (REPRODUCTION.md): inside the engine's pointwise 95 % band on
    >= 27 of 30 trials, and the late geometric mean inside the band of the engine's."""
    e = np.array(engine, float)
    lo, hi = np.percentile(e, 2.5, axis=0), np.percentile(e, 97.5, axis=0)
    g = np.array(graph, float)
    inside = int(np.sum((g >= lo) & (g <= hi)))
    late_e = np.exp(np.log(e[:, LATE]).mean(axis=1))
    late_g = float(np.exp(np.log(g[LATE]).mean()))
    late_lo, late_hi = (float(v) for v in np.percentile(late_e, [2.5, 97.5]))
    dead = 1_000_000
    return {"trials": len(graph), "inside": inside,
            "all_dead_late_graph": int(np.sum(g[LATE] >= dead)), "all_dead_late_engine": float(np.mean(e[:, LATE] >= dead)), "band_lo": lo.tolist(), "band_hi": hi.tolist(),
            "engine_median": np.median(e, axis=0).tolist(), "late_graph": late_g, "late_band": [late_lo, late_hi],
            "late_engine_median": float(np.median(late_e)),
            "learns_like_the_engine": bool(inside >= INSIDE_TRIALS and late_lo <= late_g <= late_hi)}


def plot(path: Path, v: dict, graph: list[int]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.arange(1, len(graph) + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.fill_between(t, v["band_lo"], v["band_hi"], color="0.85", label=f"engine, {ENGINE_WORLDS} trainings: 95 % band")
    ax.plot(t, v["engine_median"], color="0.4", lw=1, label="engine median")
    ax.plot(t, graph, "o-", color="C0", ms=3, label="node graph through the cameras (seed 1)")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("iterations (the paper's metric: all dead = 1,000,000)")
    ax.set_title("Learning on the graph vs the engine (lab, 2 robots)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def table(v: dict, out: Path) -> str:
    word = "**yes**" if v["learns_like_the_engine"] else "**no**"
    return (f"| trials inside the engine's 95 % band | geometric mean, trials 21-30: graph | engine band "
            f"(median) | learns like the engine |\n|---|---|---|---|\n"
            f"| {v['inside']} of {v['trials']} (rule: >= {INSIDE_TRIALS}) | {v['late_graph']:.0f} | "
            f"{v['late_band'][0]:.0f}-{v['late_band'][1]:.0f} ({v['late_engine_median']:.0f}) | {word} |\n\n"
            f"All robots dead in trials 21-30: graph {v['all_dead_late_graph']} of 10, engine "
            f"{100 * v['all_dead_late_engine']:.0f} % of its trainings' trials.\n\n"
            f"![learning on the graph]({_doc_path(out)}/curve.png)")


def _doc_path(out: Path) -> str:
    """The folder as docs/REPRODUCTION.md links it (docs/results/X -> results/X)."""
    parts = Path(out).parts
    return "/".join(parts[parts.index("docs") + 1:]) if "docs" in parts else str(out)


def band_sensor_version(sensor: str) -> str | None:
    """The behaviour version of the engine band's camera sensor (None: the field of view)."""
    from ..provenance.version import sensor_version
    model = SENSOR_MODELS[sensor]
    return None if model is None else sensor_version(model)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="graph_learning", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="the engine's band, then the graph's training (resumable)")
    r.add_argument("--out", default="results/graph_learning")
    r.add_argument("--trials", type=int, default=TRIALS)
    r.add_argument("--engine-worlds", type=int, default=ENGINE_WORLDS)
    r.add_argument("--sensor", choices=list(SENSOR_MODELS), default="fov",
                   help="the engine band's sensor: the camera's field of view, or a camera's camera sensor")
    r.add_argument("--engine-only", action="store_true",
                   help="the engine's band only (computed again when its camera sensor changed); no graph run")
    p = sub.add_parser("report", help="the plot and the verdict; --write-doc puts them into a markdown file")
    p.add_argument("--out", default="results/graph_learning")
    p.add_argument("--write-doc", default=None)
    p.add_argument("--section", default="graph_learning", help="the marked section of --write-doc")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if a.cmd == "run":
        if a.trials < 1 or a.engine_worlds < 2:
            ap.error(f"--trials >= 1 and --engine-worlds >= 2 expected, got {a.trials}, {a.engine_worlds}")
        out.mkdir(parents=True, exist_ok=True)
        band = out / "engine.json"
        kept = json.loads(band.read_text()) if band.exists() else None
        if kept is not None and kept.get("sensor", "fov") != a.sensor:
            print(f"graph_learning: {band} is a band of another sensor; remove it or use another --out",
                  file=sys.stderr)
            return 2
        version = band_sensor_version(a.sensor)
        if kept is not None and kept.get("sensor_version") != version:
            print(f"graph_learning: {band} was made with camera sensor {kept.get('sensor_version')}, "
                  f"today's is {version}: computing the band again", flush=True)
            kept = None
        if kept is None:
            t0 = time.perf_counter()
            res, cleared = engine_band(a.engine_worlds, a.trials, progress=lambda m: print(m, flush=True),
                                       camera_model=SENSOR_MODELS[a.sensor])
            with atomic_path(band) as tmp:
                tmp.write_text(json.dumps({"trials": a.trials, "worlds": a.engine_worlds, "seed": GRAPH_SEED,
                                           "sensor": a.sensor, "sensor_version": version, "results": res,
                                           "cleared": cleared}) + "\n")
            print(f"graph_learning: engine band in {time.perf_counter() - t0:.0f} s", flush=True)
        if a.engine_only:
            return 0
        t0 = time.perf_counter()
        rows = graph_training(out, a.trials, GRAPH_SEED)
        print(f"graph_learning: {len(rows)} trials on the graph in {(time.perf_counter() - t0) / 60:.1f} min",
              flush=True)
        return 0
    try:
        band = json.loads((out / "engine.json").read_text())
        engine = band["results"]
        rows = json.loads((out / "graph" / "curve.json").read_text())
    except (OSError, ValueError, KeyError) as e:
        print(f"graph_learning: nothing to report in {out}: {e}", file=sys.stderr)
        return 2
    graph = [int(r["result"]) for r in rows]
    if len(graph) != len(engine[0]):
        print(f"graph_learning: the graph ran {len(graph)} trials, the engine {len(engine[0])}", file=sys.stderr)
        return 2
    v = verdict(engine, graph)
    text = table(v, out)
    if "cleared" in band:               # the rule by blocks, with every all-dead run counted as not cleared
        v["blocks"] = blocks(band["cleared"], [bool(r["cleared"]) for r in rows])
        v["learns_like_the_engine_by_blocks"] = all(b["inside"] for b in v["blocks"])
        text += "\n\n" + block_table(v, band.get("sensor", "fov"))
    plot(out / "curve.png", v, graph)
    publish(out, v | {"graph": graph}, text, a.write_doc, a.section)
    return 0


def block_table(v: dict, sensor: str) -> str:
    lines = [f"By blocks of {BLOCK} trials (engine band: {sensor}; cleared = every mine delivered):", "",
             "| trials | graph cleared (Wilson 95 %) | engine's clear rate | inside |", "|---|---|---|---|"]
    for b in v["blocks"]:
        lines.append(f"| {b['trials'][0]}-{b['trials'][1]} | {b['graph_cleared']} of {b['of']} "
                     f"({100 * b['wilson95'][0]:.0f}-{100 * b['wilson95'][1]:.0f} %) | {100 * b['engine_rate']:.1f} % "
                     f"| {'yes' if b['inside'] else 'no'} |")
    word = "**yes**" if v["learns_like_the_engine_by_blocks"] else "**no**"
    return "\n".join(lines) + f"\n\nLearns like the engine, by blocks: {word}."


if __name__ == "__main__":
    sys.exit(main())
