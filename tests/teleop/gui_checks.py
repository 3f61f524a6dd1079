"""Checks that need a GUI window, run by tests/teleop/test_teleop.py under a virtual display (one
process for all of them: each window costs seconds to open). Prints one ``ok <name>`` line a check
and exits non-zero at the first that fails."""

import sys

import pybullet as pb

from coopenv.sim import SceneConfig, World, WorldConfig, build_scene
from coopenv.stl import make_task
from coopenv.teleop import KeyboardDevice
from coopenv.teleop.overlay import TaskOverlay, overlay_lines

calls: list[tuple] = []
configure, add_text = pb.configureDebugVisualizer, pb.addUserDebugText


def recording_configure(flag, enable, **kwargs):
    calls.append(("configure", flag, enable))
    return configure(flag, enable, **kwargs)


def recording_add_text(text, *args, **kwargs):
    calls.append(("text", text))
    return add_text(text, *args, **kwargs)


pb.configureDebugVisualizer, pb.addUserDebugText = recording_configure, recording_add_text

# the scene loads with drawing paused, and the window draws again once it is built
scene = build_scene(SceneConfig(), WorldConfig(gui=True))
RENDERING = ("configure", pb.COV_ENABLE_RENDERING)
rendering = [c[2] for c in calls if c[:2] == RENDERING]
assert rendering and rendering[-1] == 1 and rendering.count(0) == rendering.count(1), rendering
start = len(calls)
with scene.world.drawing_paused():
    with scene.world.drawing_paused():  # nested: only the outermost block draws again
        pass
    assert calls[start:] == [(*RENDERING, 0)], calls[start:]
assert calls[start:] == [(*RENDERING, 0), (*RENDERING, 1)], calls[start:]
print("ok drawing_paused")

# the overlay sends its text lines at first, then within text_period nothing, then the changed lines only
task = make_task("reach", seed=0)
p = scene.payload.state.p
overlay = TaskOverlay(scene.world, task.formula, "keys", text_period=3600.0)
calls.clear()
overlay.update(0.0, p, None, 10.0, (-1.0, 1.0), task.text)
first = [c[1] for c in calls if c[0] == "text"]
assert first == overlay_lines(task.text, 0.0, 10.0, (-1.0, 1.0), "keys"), first
calls.clear()
overlay.update(0.5, p, None, 10.0, (-1.0, 1.0), task.text)
assert not [c for c in calls if c[0] == "text"], calls
overlay.text_period = 0.0
overlay.update(0.5, p, None, 10.0, (-1.0, 1.0), task.text)
sent = [c[1] for c in calls if c[0] == "text"]
assert len(sent) == 1 and sent[0].startswith("t =   0.5 s"), sent
overlay.remove()
scene.close()
print("ok overlay_text")

# the keyboard of a window that was closed says so (a teleop run then ends as "window_closed")
world = World(WorldConfig(gui=True))
device = KeyboardDevice(world)
assert device.state(0.0).quit is False
world.close()
try:
    device.state(0.0)
except ConnectionError as exc:
    print("ok closed_window:", exc)
else:
    sys.exit("a closed window's keyboard gave a state")
