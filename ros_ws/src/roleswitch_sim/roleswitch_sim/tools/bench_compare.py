"""bench_compare: the engine of another commit against this one, side by side.

    python -m roleswitch_sim.tools.bench_compare --base REV [--rounds 3] [bench flags...]

Checks REV out into a git worktree under .cache/bench-compare/<rev>/ (kept, with its
numba cache, so a second comparison with the same REV compiles nothing; delete the
folder to drop it), then alternates `bench` runs of the two trees (REV first, then this
one, `--rounds` times), each with its own numba cache, so both see the same machine load. Prints both
tables and, per cell, the median over rounds of this tree's rate divided by REV's: the
number to quote on a shared, noisy machine. Any other flags go to `bench` unchanged.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve()
# the repository: the first folder above this file that holds ros_ws/ (ROLESWITCH_ROOT if set)
ROOT = Path(os.environ.get("ROLESWITCH_ROOT") or next(p for p in HERE.parents if (p / "ros_ws").is_dir()))


BENCH_MODULES = ("roleswitch_sim.tools.engine_bench", "roleswitch_sim.tools.bench", "roleswitch_sim.bench")


def _src_path(tree: Path) -> str:
    return os.pathsep.join(str(tree / "ros_ws" / "src" / p) for p in ("roleswitch_robot", "roleswitch_sim"))


def _bench(tree: Path, cache: Path, args: list[str]) -> dict[tuple[str, str], float]:
    env = dict(os.environ, PYTHONPATH=_src_path(tree), NUMBA_CACHE_DIR=str(cache))
    # the bench's module where that tree has it (a commit to compare against may be older)
    pkg = tree / "ros_ws" / "src" / "roleswitch_sim"
    module = next(m for m in BENCH_MODULES if (pkg / (m.replace(".", "/") + ".py")).exists())
    out = subprocess.run([sys.executable, "-m", module, *args], env=env, capture_output=True, text=True, cwd=tree)
    if out.returncode != 0:
        raise SystemExit(f"bench_compare: bench failed in {tree}:\n{out.stderr[-3000:]}")
    lines = [ln for ln in out.stdout.splitlines() if ln and not ln.startswith("#")]
    cols = lines[0].split()[1:]
    rates = {}
    for ln in lines[1:]:
        name, *vals = ln.split()
        for c, v in zip(cols, vals):
            rates[(name, c)] = float(v.replace(",", ""))
    return rates


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench_compare", description=__doc__.split("\n")[0])
    ap.add_argument("--base", required=True, help="the git revision to compare against (e.g. HEAD~3, a tag)")
    ap.add_argument("--rounds", type=int, default=3)
    a, bench_args = ap.parse_known_args(argv)
    if a.rounds < 1:
        raise SystemExit(f"bench_compare: --rounds must be >= 1, got {a.rounds}")
    rev = subprocess.run(["git", "rev-parse", "--short", a.base], cwd=ROOT, capture_output=True, text=True)
    if rev.returncode != 0:
        raise SystemExit(f"bench_compare: --base {a.base!r} is not a revision of {ROOT}")
    rev_id = rev.stdout.strip()
    cache_root = ROOT / ".cache" / "bench-compare"
    base_tree = cache_root / rev_id / "tree"
    if not (base_tree / "ros_ws").is_dir():
        subprocess.run(["git", "worktree", "prune"], cwd=ROOT)
        subprocess.run(["git", "worktree", "add", "--detach", "-q", "-f", str(base_tree), rev_id], cwd=ROOT, check=True)
    trees = {"base": (base_tree, cache_root / rev_id / "numba"), "this": (ROOT, cache_root / "this-numba")}
    print(f"# loading or compiling both engines (a cold cache compiles for minutes; cached in {cache_root})",
          flush=True)
    for tree, cache in trees.values():
        _bench(tree, cache, ["--maps", "lab", "--batches", "1", "--iterations", "10", "--repeats", "1"])
    runs: dict[str, list[dict]] = {"base": [], "this": []}
    for r in range(a.rounds):
        for name, (tree, cache) in trees.items():
            runs[name].append(_bench(tree, cache, bench_args))
            print(f"# round {r + 1}/{a.rounds}: {name} done", flush=True)
    cells = list(runs["this"][0])
    maps = list(dict.fromkeys(m for m, _ in cells))
    batches = list(dict.fromkeys(b for _, b in cells))
    for name, label in (("base", f"base {rev_id}"), ("this", "this tree")):
        print(f"\n{label}: robot-steps/s, median of {a.rounds} rounds")
        print(f"{'map':<6}" + "".join(f"{b:>14}" for b in batches))
        for m in maps:
            print(f"{m:<6}" + "".join(f"{statistics.median(r[(m, b)] for r in runs[name]):>14,.0f}" for b in batches))
    print(f"\nthis / base, median over rounds of the per-round ratio (rounds: {a.rounds})")
    print(f"{'map':<6}" + "".join(f"{b:>14}" for b in batches))
    for m in maps:
        ratios = [statistics.median(t[(m, b)] / s[(m, b)] for t, s in zip(runs["this"], runs["base"]))
                  for b in batches]
        print(f"{m:<6}" + "".join(f"{x:>14.3f}" for x in ratios))
    return 0


if __name__ == "__main__":
    sys.exit(main())
