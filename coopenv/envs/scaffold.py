"""What the Gymnasium and the PettingZoo environments share: how a constructor reads its
configuration and render mode, how an episode is closed, and the observation table their
docstrings show (built once from the layouts)."""

from __future__ import annotations

from dataclasses import replace

from ..control.observation import observation_table
from ..sim.world import DisplayUnavailableError, display_problem
from .config import EnvConfig
from .episode import Episode

__all__ = ["resolve_config", "EpisodeOwner", "with_observation_table"]


def resolve_config(config: EnvConfig | None, kwargs: dict, render_mode: str | None,
                   metadata: dict) -> tuple[EnvConfig, dict]:
    """The env's config (``config`` or ``EnvConfig(**kwargs)``, not both), with the GUI switched on
    for ``render_mode="human"``, and its metadata with ``render_fps`` at the control rate."""
    if config is not None and kwargs:
        raise TypeError("give either config or keyword arguments, not both")
    config = config if config is not None else EnvConfig(**kwargs)
    if render_mode not in (None, *metadata["render_modes"]):
        raise ValueError(f"render_mode must be one of {metadata['render_modes']} or None, got {render_mode!r}")
    if render_mode == "human":
        problem = display_problem()
        if problem is not None:  # refused here: pybullet's GUI connect would end the process
            raise DisplayUnavailableError(f"render_mode='human': {problem}")
        if not config.world.gui:
            config = replace(config, world=replace(config.world, gui=True))
    return config, {**metadata, "render_fps": int(round(1.0 / config.control_dt))}


class EpisodeOwner:
    """Holds the running :class:`~coopenv.envs.episode.Episode` (None between episodes)."""

    _episode = None

    def _next_episode(self, config: EnvConfig, rng) -> Episode:
        """A new episode on the last one's scene (rearranged in place: a reset costs ~1/10 of a
        new build, and gives the same episode)."""
        scene = self._episode.release_scene() if self._episode is not None else None
        self._episode = Episode(config, rng, scene=scene)
        return self._episode

    def _close_episode(self) -> None:
        if self._episode is not None:
            self._episode.close()
            self._episode = None


def with_observation_table(cls):
    """Class decorator: put :func:`coopenv.control.observation.observation_table` where the
    docstring says ``OBSERVATION_TABLE``."""
    cls.__doc__ = cls.__doc__.replace("    OBSERVATION_TABLE", observation_table())
    return cls
