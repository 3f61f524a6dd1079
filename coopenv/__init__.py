"""coopenv: leader-follower cooperative manipulation under STL tasks, on PyBullet.

``import coopenv`` is light: it loads no simulator and no environment API. It registers the
Gymnasium ids (``CoopManip-v0`` and its variants) by string entry points (see
:mod:`coopenv.registration`); ``coopenv.parallel_env`` and ``coopenv.env`` (PettingZoo) load the
environments when first used.
"""

__version__ = "0.6.0"

from .registration import register_when_gymnasium_loads as _register  # noqa: E402

_register()

__all__ = ["env", "parallel_env", "__version__"]


def __getattr__(name: str):
    if name in ("env", "parallel_env"):
        from .envs import parallel

        return getattr(parallel, name)
    raise AttributeError(f"module 'coopenv' has no attribute {name!r}")
