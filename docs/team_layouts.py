"""Where each team stands around its object: the grasps and the robots' bases, seen from above.

    python docs/team_layouts.py     # writes docs/team_layouts.png

Each panel builds the scene (:func:`coopenv.sim.build_scene`, the perimeter layout of
:mod:`coopenv.sim.objects`, or the paper's radial one on its slab) and draws the box, every robot's
base footprint (0.57 x 0.36 m, at its solved pose) and its grasp point: followers blue, the leader red.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

from coopenv.sim import SceneConfig, build_scene  # noqa: E402
from coopenv.sim.objects import BEAM_SIZE, PAPER_OBJECT_SIZE, TABLE_SIZE  # noqa: E402

#: (followers, object, title) of each panel
PANELS = ((2, PAPER_OBJECT_SIZE, "the paper's slab, 2 followers"), (4, BEAM_SIZE, "1.5 m beam, 4 followers"),
          (8, BEAM_SIZE, "1.5 m beam, 8 followers"), (6, TABLE_SIZE, "1 m table, 6 followers"),
          (8, TABLE_SIZE, "1 m table, 8 followers"))
BASE_FOOTPRINT = (0.57, 0.36)  # m, the youBot base's collision box (length along its heading, width)


def footprint(x: float, y: float, yaw: float) -> np.ndarray:
    length, width = BASE_FOOTPRINT
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length / 2, width / 2]
    c, s = np.cos(yaw), np.sin(yaw)
    return corners @ np.array([[c, s], [-s, c]]) + [x, y]


def draw(ax, n_followers: int, size, title: str) -> None:
    scene = build_scene(SceneConfig(n_followers=n_followers, object_size=size))
    try:
        centre = scene.payload.state.p[:2]
        ax.add_patch(Rectangle((centre[0] - size[0] / 2, centre[1] - size[1] / 2), size[0], size[1],
                               facecolor="#c9a46b", edgecolor="k", lw=0.8))
        for robot, grasp_world in zip(scene.robots, scene.team.ee_pos):
            colour = "tab:red" if robot.name.startswith("leader") else "tab:blue"
            x, y, yaw = robot.state.q[:3]
            ax.add_patch(Polygon(footprint(x, y, yaw), closed=True, facecolor=colour, alpha=0.25, edgecolor=colour))
            ax.plot(*grasp_world[:2], "o", color=colour, ms=4)
    finally:
        scene.close()
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-1.9, 1.9)
    ax.set_ylim(-1.6, 1.6)
    ax.tick_params(labelsize=7)


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.split("\n")[0]).parse_args(argv)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.0 * len(PANELS), 2.8))
    for ax, (n_followers, size, title) in zip(axes, PANELS):
        draw(ax, n_followers, size, title)
    fig.tight_layout()
    out = Path(__file__).with_name("team_layouts.png")
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
