"""The communication channel of Ch. 3.3.3."""

from __future__ import annotations

import pytest

from wbc.teleop import DelayLine


def test_delay_line_delivers_each_message_after_the_delay() -> None:
    line = DelayLine(0.026, initial="nothing yet")
    received = []
    for k in range(40):
        t = 0.002 * k
        line.send(t, k)
        received.append(line.receive(t))
    assert received[:13] == ["nothing yet"] * 13  # sent at 0, arrives at 26 ms = tick 13
    assert received[13:] == list(range(27))
    assert DelayLine(0.0, None).receive(0.0) is None
    with pytest.raises(ValueError, match="time order"):
        line.send(0.01, 99)
    with pytest.raises(ValueError, match="delay"):
        DelayLine(-1.0, 0)
