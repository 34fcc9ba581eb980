"""The developers' tools, one entry point: `rs_run roleswitch_sim tools NAME [ARGS]`
(or `python -m roleswitch_sim.tools NAME [ARGS]`); `tools NAME --help` for each.

    bench            engine throughput (robot-steps/s) on a map
    bench_compare    this tree's engine against another commit's, side by side
    compile_profile  where numba's compile time goes
    envs_bench       the outside-learner APIs (batched, PettingZoo) beside the engine's own speed
    engine_asm       the engine's machine code, compiled afresh, for comparing two builds
    phase_profile    time each phase of the world's step (rules.RULE_ORDER)
    profile_shares   where a sampled process's CPU went, from a py-spy raw profile
    state_hashes     digests of the engine's state after fixed runs (behaviour-neutral changes keep them)
    warmup           compile or load every kernel (--all: the engine too)
    trials_bench     training trials per hour on the lab: the node graph beside the engine
    views            write the shipped RViz config and Foxglove layout
    vision_bench     the barcode detector against ground truth (vision.measure)
    vision_sweep     the detector under each camera degradation at its worst
    vision_agreement triggers from camera images against the geometric ones and the camera sensor
    vision_calibration  the engine's camera sensor against the camera path: the calibration table
    vision_pole_curve   the detector's read rate against the pole's size in pixels (the sensor's limits)
    vision_small_poles  the detector on poles 3.5-8 px wide under Bayer and JPEG 50-60
    vision_speed_compare  the detector's speed against another commit's
    vision_casts     palette calibration under a lab's colour casts: shipped vs calibrated by distance
"""
from __future__ import annotations

import importlib
import sys

TOOLS = {name: f"roleswitch_sim.tools.{name}" for name in
         ("bench_compare", "compile_profile", "engine_asm", "envs_bench", "phase_profile", "profile_shares",
          "state_hashes", "trials_bench", "warmup", "views")} | \
        {f"vision_{name}": f"roleswitch_sim.vision.measure.{name}" for name in
         ("sweep", "agreement", "speed_compare", "calibration", "pole_curve", "casts")} | \
        {"bench": "roleswitch_sim.tools.engine_bench", "vision_bench": "roleswitch_sim.vision.measure.detector_bench",
         "vision_small_poles": "roleswitch_sim.vision.measure.small_poles_bench"}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in TOOLS:
        print(f"tools: unknown tool {name!r}; expected one of {', '.join(TOOLS)}", file=sys.stderr)
        return 2
    sys.argv = [f"tools {name}", *rest]
    out = importlib.import_module(TOOLS[name]).main(rest)
    return int(out or 0)


if __name__ == "__main__":
    sys.exit(main())
