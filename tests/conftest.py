import numpy as np
import pytest

from coopenv.sim import SceneConfig, build_scene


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
