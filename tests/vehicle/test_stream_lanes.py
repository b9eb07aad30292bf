"""StreamTable.due moves streams of one interval and due time together (lanes): the same ids, in the same
order, at the same times as streams scheduled one by one, whatever intervals are set and whenever it polls."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from mavsail.vehicle.streams import DEFAULT_INTERVALS_S, MIN_INTERVAL_S, StreamTable

IDS = list(DEFAULT_INTERVALS_S)


class Reference:
    """Each stream on its own, as the table's documented rules say (skip after a stall, never burst)."""

    def __init__(self, now_s: float) -> None:
        self.s = {i: [v, now_s if v != math.inf else math.inf] for i, v in DEFAULT_INTERVALS_S.items()}

    def set_interval(self, msg_id: int, interval_s: float, now_s: float) -> None:
        stream = self.s[msg_id]
        if interval_s != math.inf:
            interval_s = max(interval_s, MIN_INTERVAL_S)
        was_off = stream[0] == math.inf
        stream[0] = interval_s
        if interval_s == math.inf:
            stream[1] = math.inf
        elif was_off or stream[1] > now_s + interval_s:
            stream[1] = now_s

    def due(self, now_s: float) -> list[int]:
        out = []
        for msg_id, stream in self.s.items():
            if stream[1] <= now_s:
                out.append(msg_id)
                nxt = stream[1] + stream[0]
                stream[1] = nxt if nxt > now_s else now_s + stream[0]
        return out


steps = st.lists(
    st.one_of(
        st.tuples(st.just("poll"), st.floats(0.0, 3.0)),
        st.tuples(st.just("set"), st.sampled_from(IDS),
                  st.sampled_from([math.inf, 0.01, 0.1, 0.2, 0.25, 0.5, 1.0, 1.0 / 3.0, 2.0])),
        st.tuples(st.just("copy")),
    ),
    max_size=60,
)


@settings(max_examples=200, deadline=None)
@given(steps)
def test_lanes_give_what_streams_one_by_one_give(ops) -> None:
    table, ref, now_s = StreamTable(0.0), Reference(0.0), 0.0
    for op in ops:
        if op[0] == "poll":
            now_s += op[1]
            assert table.due(now_s) == ref.due(now_s)
        elif op[0] == "set":
            table.set_interval(op[1], op[2], now_s)
            ref.set_interval(op[1], op[2], now_s)
        else:
            table = table.copy()
        assert table.next_deadline() == min(s[1] for s in ref.s.values())
    for _ in range(50):  # and on from there, at its own deadlines
        now_s = table.next_deadline()
        if now_s == math.inf:
            break
        assert table.due(now_s) == ref.due(now_s)
