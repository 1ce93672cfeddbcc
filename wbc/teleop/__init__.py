"""Haptic teleoperation through a virtual spring (Park 2006, Ch. 3): the master device, the
simulated operator and the communication channel; the slave is any force-controlled robot
(``wbc.experiments.teleop`` runs the thesis's PUMA560)."""

from wbc.teleop.channel import DelayLine
from wbc.teleop.master import MasterDevice
from wbc.teleop.operator import Press, ScriptedOperator, Travel

__all__ = ["DelayLine", "MasterDevice", "Press", "ScriptedOperator", "Travel"]
