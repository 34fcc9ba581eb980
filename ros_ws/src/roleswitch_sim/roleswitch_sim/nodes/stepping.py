"""When the simulated world takes its next step (no ROS here: world_sim's clock).

Two modes (world_sim `mode`):
- lockstep: iteration k is stepped as soon as every robot has answered k (its
  behaviour_state stamped k), or after `lockstep_timeout` s without some answers (the
  silent robots are stopped for that step, and the run may no longer repeat); meanwhile
  the iteration's sensors are re-sent to the silent robots every `resend` s.
- realtime: a step every tick of the node's `rate_hz` timer, on each robot's latest
  commands; a robot whose commands are older than `cmd_vel_timeout` s is stopped, as a
  Pioneer driver does.
Both start once every robot has answered iteration 0, or after `startup_timeout` s
(node start-up is not a missed deadline); realtime then goes on re-sending iteration 0
for `settle` s before its first step: what every process still does in its first seconds
(DDS matching the late endpoints, first calls of each code path) would otherwise make the
first steps late. `time_limit` > 0 ends the run after that many wall seconds of running.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

MODES = ("lockstep", "realtime")


@dataclass
class Decision:
    """What the node should do now. action: "wait", "resend", "step" or "time_limit"."""
    action: str
    fresh: list[bool] = field(default_factory=list)      # step: whose commands count (others are stopped)
    resend_to: list[int] = field(default_factory=list)   # resend: the robots whose answer is missing
    silent: list[int] = field(default_factory=list)      # a lockstep step after the timeout: who did not answer
    started: bool = False                                # every robot's first answer is in: running from now
    gave_up: list[int] = field(default_factory=list)     # startup_timeout passed without these robots
    waiting_for: list[int] = field(default_factory=list)  # still starting up: say who keeps the run waiting


class StepClock:
    """The stepping rule of one world_sim run; times are monotonic seconds."""

    def __init__(self, mode: str, lockstep_timeout: float = 0.5, resend: float = 0.1,
                 cmd_timeout: float = 0.6, startup_timeout: float = 60.0, time_limit: float = 0.0,
                 now: float = 0.0, settle: float = 0.0) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        self.mode = mode
        self.lockstep_timeout, self.resend, self.cmd_timeout = lockstep_timeout, resend, cmd_timeout
        self.startup_timeout, self.time_limit = startup_timeout, time_limit
        self.settle = settle if mode == "realtime" else 0.0
        self.restart(now)

    def restart(self, now: float) -> None:
        self.started = now            # start-up, then (once running) the run's start
        self.waiting = True           # until every robot answered once (or startup_timeout)
        self.running = False          # from the first step on
        self.settle_end = float("inf")
        self.waiting_reported = 0.0
        self.timeouts = 0             # lockstep steps taken without every answer
        self.sent_first = self.sent_wall = -float("inf")

    def sent(self, now: float, first: bool) -> None:
        """The node published an iteration's sensors (first: a new iteration, not a re-send)."""
        self.sent_wall = now
        if first:
            self.sent_first = now

    def all_answered(self, answered: Sequence[int], k: int) -> bool:
        """Lockstep: may iteration k be stepped at once (an answer just came in)?"""
        return self.mode == "lockstep" and not self.waiting and all(a >= k for a in answered)

    def news(self, d: Decision, names: Callable[[Sequence[int]], str], now: float) -> list[tuple[str, str]]:
        """What a tick's decision `d` tells the user about start-up: [(log level, line)]."""
        out = []
        if d.gave_up:
            out.append(("warning", f"no answer from {names(d.gave_up)} after {self.startup_timeout:.0f} s: "
                                   "starting without them"))
        if d.waiting_for:
            out.append(("info", f"waiting for the first answer of {names(d.waiting_for)} "
                                f"({now - self.started:.0f} s of {self.startup_timeout:.0f} s)"))
        if d.started:
            out.append(("info", "every robot answered: running"))
        return out

    def tick(self, now: float, k: int, answered: Sequence[int], cmd_age: Sequence[float] = ()) -> Decision:
        """answered[i]: the last iteration robot i answered (-1: none yet); cmd_age[i]:
        realtime, seconds since robot i's latest command."""
        if self.waiting and any(a < 0 for a in answered):
            missing = [i for i, a in enumerate(answered) if a < 0]
            if now - self.started > self.startup_timeout:
                self.waiting = False
                self.settle_end = now
                return Decision("wait", gave_up=missing)
            d = Decision("resend" if now - self.sent_wall > self.resend else "wait",
                         resend_to=[i for i, a in enumerate(answered) if a < k])
            if now - self.started > self.waiting_reported + 10.0:
                self.waiting_reported = now - self.started
                d.waiting_for = missing
            return d
        if self.waiting:
            self.waiting = False
            self.started, self.settle_end = now, now + self.settle
        if now < self.settle_end:     # realtime, settling: iteration 0 again to every robot
            return Decision("resend" if now - self.sent_wall > self.resend else "wait",
                            resend_to=list(range(len(answered))))
        started = not self.running
        if started:
            self.running, self.started = True, now
        if self.time_limit > 0 and now - self.started > self.time_limit:
            return Decision("time_limit")
        if self.mode == "realtime":
            return Decision("step", fresh=[age <= self.cmd_timeout for age in cmd_age], started=started)
        fresh = [a >= k for a in answered]
        if all(fresh):
            return Decision("step", fresh=fresh, started=started)
        if now - self.sent_first > self.lockstep_timeout:
            self.timeouts += 1
            return Decision("step", fresh=fresh, silent=[i for i, f in enumerate(fresh) if not f], started=started)
        if now - self.sent_wall > self.resend:
            return Decision("resend", resend_to=[i for i, f in enumerate(fresh) if not f], started=started)
        return Decision("wait", started=started)
