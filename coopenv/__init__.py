"""coopenv: leader-follower cooperative manipulation under STL tasks, on PyBullet."""

__version__ = "0.1.0"
