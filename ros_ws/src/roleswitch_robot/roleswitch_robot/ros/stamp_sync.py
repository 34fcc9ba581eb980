"""Lockstep input gathering: one world iteration's messages share a header stamp; hand
them over together, once every one of them is in.

Callbacks of different topics run in any order, so without this a node could decide
iteration k on the pose of k-1 — a run would not be reproducible. The world tells how
many events it published for an iteration in that iteration's RobotStatus
(`event_count`), so a gatherer that needs events waits for exactly that many.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable

StampKey = tuple[int, int]
EVENTS = "events"
STATUS = "status"


def stamp_key(msg) -> StampKey:
    s = msg.header.stamp
    return int(s.sec), int(s.nanosec)


class StampSync:
    """Collects the messages named in `required` (plus, with `with_events`, the iteration's
    BehaviourEvents) per stamp and calls `on_ready(key, bundle)` once per stamp, in stamp
    order. Stamps older than the last finished one are ignored; a re-sent copy of the last
    finished one calls `on_repeat(key, name)` (answer again: the first answer may be lost)."""

    def __init__(self, required: Iterable[str], on_ready: Callable[[StampKey, dict], None],
                 with_events: bool = False, keep: int = 16,
                 on_repeat: Callable[[StampKey, str], None] | None = None) -> None:
        self.required = frozenset(required)
        if with_events and STATUS not in self.required:
            raise ValueError("StampSync: events are counted by the status message: require 'status'")
        self.on_ready, self.on_repeat, self.with_events, self.keep = on_ready, on_repeat, with_events, keep
        self.pending: dict[StampKey, dict] = {}
        self.done: StampKey | None = None

    def is_done(self, key: StampKey) -> bool:
        return self.done is not None and key <= self.done

    def put(self, name: str, msg) -> None:
        key = stamp_key(msg)
        if self.is_done(key):
            if key == self.done and self.on_repeat is not None:
                self.on_repeat(key, name)
            return
        bundle = self.pending.setdefault(key, {EVENTS: []})
        if name == EVENTS:
            bundle[EVENTS].append(msg)
        else:
            bundle[name] = msg          # a re-sent copy has the same content
        if self._complete(bundle):
            self.done = key
            for k in [k for k in self.pending if k <= key]:
                del self.pending[k]
            bundle[EVENTS].sort(key=lambda e: e.event)    # one order, whatever the arrival order
            self.on_ready(key, bundle)
        elif len(self.pending) > self.keep:          # a stamp that never completes (lost peer)
            del self.pending[min(self.pending)]

    def _complete(self, bundle: dict) -> bool:
        if not self.required <= bundle.keys():
            return False
        return not self.with_events or len(bundle[EVENTS]) >= int(bundle[STATUS].event_count)
