"""Behaviours: schedules of contact sets and task references over time (Ch. 5.3–5.4), and the
runner that steps any of them in MuJoCo, records and measures it."""

from wbc.behaviours.behaviour import Behaviour, Phase, Schedule, Sensed
from wbc.behaviours.gait import Move, WalkPlan, footsteps, sideways, straight, turn
from wbc.behaviours.jump import Jump
from wbc.behaviours.runner import Push, run
from wbc.behaviours.stand import Stand
from wbc.behaviours.walk import Walk

__all__ = [
    "Behaviour", "Jump", "Move", "Phase", "Push", "Schedule", "Sensed", "Stand", "Walk", "WalkPlan",
    "footsteps", "run", "sideways", "straight", "turn",
]
