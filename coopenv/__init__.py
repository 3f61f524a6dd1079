"""coopenv: leader-follower cooperative manipulation under STL tasks, on PyBullet.

``import coopenv`` registers the Gymnasium environments (``CoopManip-v0`` and its variants).
"""

__version__ = "0.1.0"

from .envs.parallel import env, parallel_env  # noqa: E402
from .envs.registration import register_envs as _register_envs  # noqa: E402

_register_envs()

__all__ = ["env", "parallel_env", "__version__"]
