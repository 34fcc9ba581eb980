"""Lockstep input gathering (roleswitch_robot.ros.stamp_sync): pure Python, no ROS."""
from __future__ import annotations

import itertools
from types import SimpleNamespace

import pytest

from roleswitch_robot.ros.stamp_sync import StampSync


def msg(k: int, **fields):
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=k // 10, nanosec=(k % 10) * 100_000_000)),
                           **fields)


def test_fires_once_per_stamp_when_all_inputs_and_counted_events_are_in_any_order():
    inputs = [("pose", msg(3)), ("status", msg(3, event_count=2)), ("events", msg(3, event=5)),
              ("events", msg(3, event=1)), ("blobs", msg(3))]
    for order in itertools.permutations(inputs):
        got = []
        s = StampSync(("pose", "status", "blobs"), lambda key, b, got=got: got.append((key, b)), with_events=True)
        for name, m in order:
            s.put(name, m)
        assert len(got) == 1
        key, bundle = got[0]
        assert key == (0, 300_000_000)
        assert [e.event for e in bundle["events"]] == [1, 5]      # one order whatever came first
        s.put("pose", msg(3))                                      # a re-sent copy: no second decision
        assert len(got) == 1


def test_waits_for_the_events_the_status_announces():
    got = []
    s = StampSync(("status",), lambda key, b: got.append(key), with_events=True)
    s.put("status", msg(1, event_count=1))
    assert got == []
    s.put("events", msg(1, event=2))
    assert got == [(0, 100_000_000)]


def test_older_stamps_are_dropped_and_repeats_of_the_last_are_reported():
    got, repeats = [], []
    s = StampSync(("a",), lambda key, b: got.append(key), on_repeat=lambda key, name: repeats.append((key, name)))
    s.put("a", msg(5))
    s.put("a", msg(4))       # late copy of an older iteration
    s.put("a", msg(5))       # the world re-sent the last one
    assert got == [(0, 500_000_000)] and repeats == [((0, 500_000_000), "a")]


def test_incomplete_stamps_do_not_pile_up():
    s = StampSync(("a", "b"), lambda key, b: None, keep=4)
    for k in range(20):
        s.put("a", msg(k))
    assert len(s.pending) <= 5


def test_events_need_a_status_to_count_them():
    with pytest.raises(ValueError, match="status"):
        StampSync(("a",), lambda key, b: None, with_events=True)
