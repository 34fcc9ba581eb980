"""Where a sampled process's CPU went: shares of functions in a py-spy profile.

    py-spy record -p PID -d 15 -r 250 -f raw -o prof.txt     # a running node's process
    python -m roleswitch_sim.tools.profile_shares prof.txt [--top 25] [--match NAME ...]

Reads py-spy's `raw` (collapsed stacks: frames joined by ';', then a sample count; a
sample with no Python frame has an empty stack, NO_FRAME here) and
prints, of all samples, each function's inclusive share (samples with it anywhere on the
stack) and self share (samples with it on top); --match NAME prints the inclusive share of
the frames whose text contains NAME (e.g. `Publisher.publish`, `BlobDetector._image`).
"""
from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

NO_FRAME = "(no Python frame)"


def stacks(path: Path) -> list[tuple[list[str], int]]:
    """(frames, samples) of each line of a py-spy raw file."""
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        stack, _, count = line.rpartition(" ")
        if not count.isdigit():
            raise SystemExit(f"{path}:{n}: not a py-spy raw line (frames;...;frames COUNT): {line[:80]!r}")
        out.append((stack.split(";") if stack else [NO_FRAME], int(count)))
    return out


def shares(path: Path) -> tuple[int, Counter, Counter]:
    """(samples, inclusive counts per frame, self counts per frame) of a py-spy raw file."""
    total, inclusive, own = 0, Counter(), Counter()
    for frames, k in stacks(path):
        total += k
        own[frames[-1]] += k
        inclusive.update({f: k for f in set(frames)})
    return total, inclusive, own


def matched(path: Path, name: str) -> int:
    """Samples with a frame containing `name` anywhere on the stack (each sample once)."""
    return sum(k for frames, k in stacks(path) if any(name in f for f in frames))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="profile_shares", description=__doc__.split("\n")[0])
    ap.add_argument("profile", type=Path, help="py-spy record -f raw output")
    ap.add_argument("--top", type=int, default=25, help="functions to list by inclusive share (default 25)")
    ap.add_argument("--match", action="append", default=[], metavar="NAME",
                    help="print the inclusive share of frames containing NAME (repeatable)")
    a = ap.parse_args(argv)
    if not a.profile.is_file():
        raise SystemExit(f"profile_shares: no file {a.profile}")
    total, inclusive, own = shares(a.profile)
    if not total:
        raise SystemExit(f"profile_shares: {a.profile} holds no samples")
    print(f"{total} samples")
    for name in a.match:
        print(f"{100 * matched(a.profile, name) / total:5.1f} %  {name}")
    print("inclusive  self  function")
    for f, k in inclusive.most_common(a.top):
        print(f"{100 * k / total:7.1f} % {100 * own[f] / total:5.1f} %  {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
