"""The engine's machine code, compiled afresh, written out with numba's per-compile names
made neutral, so that two builds can be compared with `cmp` (a compile-time change that
should leave the code alone: docs/PERFORMANCE.md §5).

    python -m roleswitch_sim.tools.engine_asm --out a.s                  # as the project compiles
    python -m roleswitch_sim.tools.engine_asm --out b.s --numba-copies   # numba's inliner left as it is
    cmp a.s b.s

It compiles into an empty temporary numba cache (machine code cannot be read back from
a cached function), so each run is a cold compile of the engine (about a minute).
"""
from __future__ import annotations

import argparse
import hashlib
import os
import re
import sys
import tempfile
import time

# numba names kernels after object addresses and unique counters, which differ per process
_PER_COMPILE = (re.compile(r"0x[0-9a-f]{8,}"), re.compile(r"[0-9]{10,}"))


def neutral(asm: str) -> str:
    for pattern in _PER_COMPILE:
        asm = pattern.sub("N", asm)
    return asm


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="tools engine_asm", description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="file to write the machine code to")
    ap.add_argument("--numba-copies", action="store_true",
                    help="compile with numba's inliner as it is (ROLESWITCH_NUMBA_COPIES=1, core.jit)")
    a = ap.parse_args(argv)
    if "numba" in sys.modules:
        ap.error("must run in a fresh process (numba is already imported)")
    if a.numba_copies:
        os.environ["ROLESWITCH_NUMBA_COPIES"] = "1"
    with tempfile.TemporaryDirectory(prefix="engine-asm-") as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache
        from roleswitch_robot import numba_inliner

        from ..world import driver
        from ..world.engine_load import warm_engine
        t0 = time.perf_counter()
        warm_engine()
        text = "\n".join(neutral(f.inspect_asm(sig)) for f in (driver.step_worlds, driver.world_iteration)
                         for sig in f.signatures)
    with open(a.out, "w") as f:
        f.write(text)
    print(f"engine_asm: {a.out}, {len(text):,} characters, sha256 {hashlib.sha256(text.encode()).hexdigest()[:16]}; "
          f"inliner copies {'spared' if numba_inliner.applied() else 'kept'}; "
          f"compiled in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
