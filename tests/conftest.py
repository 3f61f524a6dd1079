import numpy as np
import pytest

from coopenv.sim import SceneConfig, build_scene


def pytest_collection_modifyitems(config, items):
    """The modules that hold long tests (marked slow) first, each module's tests together and in
    their collected order (its module fixtures are built once): with ``-n 2`` a long test handed
    out last keeps one worker busy while the other has nothing left (a minute of the suite's wall
    time on two cores)."""
    slow_modules = {item.nodeid.split("::")[0] for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.nodeid.split("::")[0] not in slow_modules)


@pytest.fixture
def scene():
    s = build_scene(SceneConfig())
    yield s
    s.close()


def hold_wrenches(scene):
    """Constant upward force m_o g / N_f on each follower's end-effector, nothing on the leaders."""
    m = scene.payload.mass
    g = scene.world.config.gravity
    nf = scene.config.n_followers
    out = [np.zeros(6) for _ in scene.robots]
    for i in range(nf):
        out[i][2] = m * g / nf
    return out
