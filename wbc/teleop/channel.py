"""A one-way communication channel with a fixed delay (Ch. 3.3.3: 26 ms each way over the
thesis's wireless link)."""

from __future__ import annotations

from collections import deque
from typing import Any

from tasks.base import require_positive


class DelayLine:
    """Messages sent at time t arrive at t + ``delay`` (s); the receiver holds the newest arrived.

    ``initial`` is what the receiver holds before the first message arrives.
    """

    def __init__(self, delay: float, initial: Any):
        require_positive("delay", delay, "s", allow_zero=True)
        self.delay = float(delay)
        self._queue: deque[tuple[float, Any]] = deque()
        self._held = initial
        self._last_sent = float("-inf")

    def send(self, t: float, message: Any) -> None:
        """Send ``message`` at time ``t`` (s); times must not go back."""
        if t < self._last_sent:
            raise ValueError(f"t = {t!r} s is invalid: messages must be sent in time order (last at {self._last_sent} s)")
        self._last_sent = t
        self._queue.append((t, message))

    def receive(self, t: float) -> Any:
        """The newest message sent at or before ``t − delay`` (s), else the one held before."""
        while self._queue and self._queue[0][0] <= t - self.delay + 1e-12:
            self._held = self._queue.popleft()[1]
        return self._held
