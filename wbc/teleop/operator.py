"""A simulated operator: a hand of set impedance moving the master along a script (Ch. 3.4).

The hand pulls the master towards its own reference, F_h = K_h (x_h − x_m) + B_h (ẋ_h − ẋ_m)
(defaults 300 N/m and 8 N·s/m, a relaxed grip on a stylus: this model's choice). The script is
written in the slave's workspace (offsets from the slave's start, m) and divided by the position
scale s_p for the master. A :class:`Travel` moves the reference in a straight line. A
:class:`Press` regulates the force the operator feels (the device's feedback, divided by the force
scale s_f, as the slave force it stands for) to the wanted one, as the thesis's operator "asked
to contact different objects with the same amount of force": the reference goes down at
``speed`` while the felt force is far below it, slower as it nears it, back up when above,
``speed · clip((f − f_felt)/(f/2), −1, 1)``; once the felt force is within 10 % of the wanted one
this goes on for ``hold`` s, then the reference rises back to where the press began.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tasks.base import require, require_positive


@dataclass(frozen=True)
class Travel:
    """Move the hand to ``target`` (slave workspace offset, m) at ``speed`` (m/s, slave side)."""

    target: tuple[float, float, float]
    speed: float = 0.1
    name: str = "free"

    def __post_init__(self) -> None:
        require(len(self.target) == 3 and all(np.isfinite(self.target)), "target", self.target, "must be 3 finite metres")
        require_positive("speed", self.speed, "m/s")


@dataclass(frozen=True)
class Press:
    """Press down on ``name`` until ``force`` (N, slave side) is felt, at ``speed`` (m/s), hold ``hold`` s.

    ``depth`` (m) bounds how far below its start the hand goes looking for the force.
    """

    name: str
    force: float = 10.0
    speed: float = 0.05
    hold: float = 1.5
    depth: float = 0.15

    def __post_init__(self) -> None:
        for field in ("force", "speed", "hold", "depth"):
            require_positive(field, getattr(self, field), "")


class ScriptedOperator:
    """The hand and its script; ``force(dt, position, velocity, felt)`` at the master's rate."""

    def __init__(
        self,
        script: Sequence[Travel | Press],
        position_scale: float = 2.0,
        force_scale: float = 0.1,
        stiffness: float = 300.0,
        damping: float = 8.0,
    ):
        require(len(script) > 0, "script", script, "needs at least one segment")
        for name, value in (("position_scale", position_scale), ("force_scale", force_scale), ("stiffness", stiffness), ("damping", damping)):
            require_positive(name, value, "")
        self.script = list(script)
        self.s_p, self.s_f = float(position_scale), float(force_scale)
        self.stiffness, self.damping = float(stiffness), float(damping)
        self.reference = np.zeros(3)
        self.reference_velocity = np.zeros(3)
        self.index, self.phase, self._phase_time, self._press_start = 0, "go", 0.0, np.zeros(3)
        self.pressing_reached: list[bool] = []

    @property
    def done(self) -> bool:
        return self.index >= len(self.script)

    @property
    def segment(self) -> str:
        """The name of the current segment (``"free"`` between presses, after the script and while
        a press is still descending towards or lifting from its object)."""
        if self.done:
            return "free"
        return self.script[self.index].name

    def force(self, dt: float, position: np.ndarray, velocity: np.ndarray, felt: np.ndarray) -> np.ndarray:
        """Advance the script by ``dt`` s and return the hand's force on the master (N).

        ``felt``: the device's force on the hand (N, master side)."""
        self._advance(dt, np.asarray(felt, dtype=float) / self.s_f)
        return self.stiffness * (self.reference - position) + self.damping * (self.reference_velocity - velocity)

    def _advance(self, dt: float, felt_slave: np.ndarray) -> None:
        self.reference_velocity = np.zeros(3)
        if self.done:
            return
        segment = self.script[self.index]
        if isinstance(segment, Travel):
            self._move_towards(np.asarray(segment.target) / self.s_p, segment.speed / self.s_p, dt)
            return
        if self.phase == "go":
            self._press_start, self.phase = self.reference.copy(), "descend"
        if self.phase in ("descend", "hold"):
            error = segment.force - felt_slave[2]
            rate = segment.speed / self.s_p * float(np.clip(error / (0.5 * segment.force), -1.0, 1.0))
            lowest = self._press_start[2] - segment.depth / self.s_p
            self.reference[2] = float(np.clip(self.reference[2] - rate * dt, lowest, self._press_start[2]))
            self.reference_velocity = np.array([0.0, 0.0, -rate])
            if self.phase == "descend" and abs(error) <= 0.1 * segment.force:
                self.phase, self._phase_time = "hold", 0.0
                self.pressing_reached.append(True)
            elif self.phase == "hold":
                self._phase_time += dt
                if self._phase_time >= segment.hold:
                    self.phase = "lift"
            elif self.reference[2] <= lowest:
                self.pressing_reached.append(False)
                self.phase = "lift"
        else:
            self._move_towards(self._press_start, segment.speed / self.s_p, dt)

    def _move_towards(self, target: np.ndarray, speed: float, dt: float, finish: bool = True) -> None:
        step = target - self.reference
        distance = float(np.linalg.norm(step))
        if distance <= speed * dt:
            self.reference = target.copy()
            if finish:
                self.index, self.phase = self.index + 1, "go"
            return
        direction = step / distance
        self.reference = self.reference + direction * speed * dt
        self.reference_velocity = direction * speed
