"""Teleoperation: devices (keyboard, scripted), the teleoperated leader, overlays and demonstrations."""

from .demonstrations import Demonstration, DemonstrationRecorder, load_demonstration
from .devices import KEY_BINDINGS, KEY_HELP, Device, DeviceState, KeyboardDevice, ScriptedDevice, command_from_events
from .leader import TeleopConfig, TeleopLeader

__all__ = [
    "Demonstration",
    "DemonstrationRecorder",
    "Device",
    "DeviceState",
    "KEY_BINDINGS",
    "KEY_HELP",
    "KeyboardDevice",
    "ScriptedDevice",
    "TeleopConfig",
    "TeleopLeader",
    "command_from_events",
    "load_demonstration",
]
