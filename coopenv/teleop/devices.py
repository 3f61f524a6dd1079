"""Input devices for a person (or a script) leading the team, on robosuite's pattern: a device is
started, then asked for its state (the commanded motion and any reset or quit request) at every
control step.

* :class:`KeyboardDevice` reads pybullet's own GUI keyboard events (``getKeyboardEvents`` through
  the world's client): the arrow keys move the object in x and y, ``u`` / ``j`` raise and lower it,
  ``,`` / ``.`` turn it about z, ``r`` asks for a reset, ``q`` or Escape to quit. A key moves the
  object while it is held (pybullet reports it down at every poll) and stops when released.
* :class:`ScriptedDevice` replays a list of (duration, velocity) segments against the episode's
  time: for tests and reproducible demonstrations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["DeviceState", "Device", "KeyboardDevice", "ScriptedDevice", "KEY_BINDINGS", "command_from_events"]

#: pybullet's key-event flags (pybullet.KEY_IS_DOWN, KEY_WAS_TRIGGERED, KEY_WAS_RELEASED)
KEY_IS_DOWN, KEY_WAS_TRIGGERED, KEY_WAS_RELEASED = 1, 2, 4
#: pybullet's key codes of the special keys used here
B3G_LEFT_ARROW, B3G_RIGHT_ARROW, B3G_UP_ARROW, B3G_DOWN_ARROW = 65295, 65296, 65297, 65298
ESCAPE = 27

#: key code -> (twist axis, direction); axes 0-2 linear x, y, z, 5 yaw rate
KEY_BINDINGS: dict[int, tuple[int, float]] = {
    B3G_RIGHT_ARROW: (0, 1.0),
    B3G_LEFT_ARROW: (0, -1.0),
    B3G_UP_ARROW: (1, 1.0),
    B3G_DOWN_ARROW: (1, -1.0),
    ord("u"): (2, 1.0),
    ord("j"): (2, -1.0),
    ord(","): (5, 1.0),
    ord("."): (5, -1.0),
}
RESET_KEYS = (ord("r"),)
QUIT_KEYS = (ord("q"), ESCAPE)
KEY_HELP = "arrows: move x/y   u/j: up/down   ,/.: turn   r: reset   q/Esc: quit"


@dataclass
class DeviceState:
    """What a device commands now: the object's twist [v (3); omega (3)] in the world frame as
    fractions of the leader's speed limits (each in [-1, 1]), and whether a reset or quit was asked."""

    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    reset: bool = False
    quit: bool = False


class Device:
    """Base class: ``start()`` once, then ``state(t)`` at every control step, ``stop()`` at the end."""

    def start(self) -> None:
        pass

    def state(self, t: float) -> DeviceState:
        raise NotImplementedError

    def stop(self) -> None:
        pass


def command_from_events(events: dict, bindings: dict = KEY_BINDINGS) -> DeviceState:
    """The commanded state for one poll of pybullet's ``getKeyboardEvents()`` ({key code: flags}).

    A bound key counts while its KEY_IS_DOWN flag is set (held keys are reported at every poll, so
    the motion lasts as long as the key is held); a key only released (KEY_WAS_RELEASED without
    KEY_IS_DOWN) commands nothing. Opposite keys cancel. Reset and quit act on a press.
    """
    if not isinstance(events, dict):
        raise TypeError(f"events must be the dict getKeyboardEvents returns, got {type(events).__name__}")
    v = np.zeros(6)
    for key, flags in events.items():
        if key in bindings and flags & KEY_IS_DOWN:
            axis, sign = bindings[key]
            v[axis] += sign
    pressed = {k for k, f in events.items() if f & (KEY_IS_DOWN | KEY_WAS_TRIGGERED)}
    return DeviceState(
        velocity=np.clip(v, -1.0, 1.0),
        reset=any(k in pressed for k in RESET_KEYS),
        quit=any(k in pressed for k in QUIT_KEYS),
    )


class KeyboardDevice(Device):
    """The keyboard of pybullet's GUI window (the world must have been opened with ``gui=True``)."""

    def __init__(self, world):
        if not world.config.gui:
            raise ValueError("KeyboardDevice: the world has no GUI window (WorldConfig(gui=True))")
        self.world = world

    def state(self, t: float) -> DeviceState:
        import pybullet as pb

        try:
            events = pb.getKeyboardEvents(physicsClientId=self.world.client_id)
        except pb.error as exc:  # the window was closed
            raise ConnectionError(f"the GUI window is gone ({exc})") from None
        return command_from_events(events)


class ScriptedDevice(Device):
    """Replays ``segments`` = [(duration s, velocity (6,) in [-1, 1]), ...] from t = 0, then
    commands rest (and, with ``quit_at_end``, quits)."""

    def __init__(self, segments, quit_at_end: bool = False):
        self.segments = []
        for k, (duration, velocity) in enumerate(segments):
            v = np.asarray(velocity, dtype=float)
            if not (np.isfinite(duration) and duration > 0):
                raise ValueError(f"segments[{k}]: duration must be positive, got {duration!r}")
            if v.shape != (6,) or not np.all(np.isfinite(v)) or np.any(np.abs(v) > 1):
                raise ValueError(f"segments[{k}]: velocity must be 6 values in [-1, 1], got {velocity!r}")
            self.segments.append((float(duration), v))
        self.ends = np.cumsum([d for d, _ in self.segments]) if self.segments else np.zeros(0)
        self.quit_at_end = quit_at_end

    def state(self, t: float) -> DeviceState:
        i = int(np.searchsorted(self.ends, t, side="right"))
        if i >= len(self.segments):
            return DeviceState(quit=self.quit_at_end)
        return DeviceState(velocity=self.segments[i][1].copy())
