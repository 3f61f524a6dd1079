"""The carried object's geometry: a box of any size, its model file, and where a team grasps it.

The paper's object is a 0.5 x 0.5 x 0.02 m slab grasped on a 0.22 m circle (the bundled
``urdf/slab.urdf``, :data:`PAPER_OBJECT_SIZE`); a beam or a table for a larger team is a box of
another size, whose URDF :func:`object_urdf` writes once per geometry into a per-user cache (the
package's own folder may not be writable in an installed wheel).

Grasp layouts (:data:`GRASP_LAYOUTS`, ``SceneConfig.grasp_layout``):

* ``"radial"``: each grasp at ``grasp_radius`` from the centre, at the robot's bearing
  (``SceneConfig.angles``), approached towards the centre; the paper's layout, the default on
  its slab.
* ``"perimeter"``: the grasps on the rectangle ``grasp_inset`` in from the edges, in equal arcs
  along it (:func:`perimeter_slots`), each approached along its edge's inward normal: every
  follower's grasp has its opposite one through the centre when there is an even number of
  them, so equal lifting forces put no moment on the object (the radial layout's reason for
  evenly spaced followers). The whole arrangement is slid along the perimeter to put the leader
  at an edge's middle where that keeps every grasp clear of the corners, else as far from them
  as it can (:func:`perimeter_grasps`); the default for every other size.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["PAPER_OBJECT_SIZE", "BEAM_SIZE", "TABLE_SIZE", "GRASP_LAYOUTS", "CORNER_CLEARANCE", "box_inertia",
           "object_urdf_text", "object_urdf", "perimeter_arcs", "perimeter_grasps", "perimeter_slots", "radial_grasps"]

#: The paper's slab (length x, width y, thickness z; m), the bundled urdf/slab.urdf.
PAPER_OBJECT_SIZE = (0.5, 0.5, 0.02)
#: Two boxes for larger teams: a 1.5 x 0.5 m beam and a 1 m square table top (each holds up to nine
#: followers beside one leader in the perimeter layout, :func:`coopenv.sim.largest_team`).
BEAM_SIZE = (1.5, 0.5, 0.02)
TABLE_SIZE = (1.0, 1.0, 0.02)
GRASP_LAYOUTS = ("radial", "perimeter")


def box_inertia(size, mass: float) -> np.ndarray:
    """The principal moments (kg m^2) of a uniform box of ``size`` (x, y, z; m) about its centre."""
    x, y, z = (float(v) for v in size)
    return mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


def object_urdf_text(size, com_offset=(0.0, 0.0, 0.0), mass: float = 0.05) -> str:
    """The URDF of a box of ``size`` whose body frame is its centre of mass, ``com_offset`` (m,
    object frame) from the geometric centre: the box is drawn and collides ``-com_offset`` from
    the frame. The inertia is the uniform box's (the mass is set at run time and the inertia
    scaled with it, :meth:`coopenv.sim.Payload.set_mass`)."""
    box = " ".join(f"{float(v):.6g}" for v in size)
    shift = " ".join(f"{-float(v):.6g}" for v in com_offset)
    ixx, iyy, izz = box_inertia(size, mass)
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- A {box} m box, its centre of mass {list(com_offset)} m from its geometric centre "
        "(coopenv.sim.objects). -->\n"
        '<robot name="slab">\n'
        '  <material name="wood"><color rgba="0.75 0.6 0.4 1.0"/></material>\n'
        '  <link name="slab">\n'
        f'    <inertial><origin xyz="0 0 0"/><mass value="{mass:.6g}"/>\n'
        f'      <inertia ixx="{ixx:.8g}" ixy="0" ixz="0" iyy="{iyy:.8g}" iyz="0" izz="{izz:.8g}"/></inertial>\n'
        f'    <visual><origin xyz="{shift}"/><geometry><box size="{box}"/></geometry>'
        '<material name="wood"/></visual>\n'
        f'    <collision><origin xyz="{shift}"/><geometry><box size="{box}"/></geometry></collision>\n'
        "  </link>\n"
        "</robot>\n"
    )


def object_cache_dir() -> Path:
    """Where generated object URDFs are kept: ``$COOPENV_CACHE`` or the temporary folder's
    ``coopenv-objects-<user>``."""
    root = os.environ.get("COOPENV_CACHE")
    if root:
        return Path(root) / "objects"
    user = os.getuid() if hasattr(os, "getuid") else os.getlogin()
    return Path(tempfile.gettempdir()) / f"coopenv-objects-{user}"


def object_urdf(size, com_offset=(0.0, 0.0, 0.0)) -> Path:
    """The URDF file of this geometry (:func:`object_urdf_text`), written once: its name is a
    digest of its text, and it is written to a temporary name and renamed, so processes building
    scenes side by side never read a half-written file."""
    text = object_urdf_text(size, com_offset)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = object_cache_dir()
    path = folder / f"box_{digest}.urdf"
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        fd, partial = tempfile.mkstemp(dir=folder, suffix=".part")
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(partial, path)
    return path


def radial_grasps(angles, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """``(points, normals)`` of the radial layout: (N, 2) grasp points at ``radius`` from the
    geometric centre at each bearing, and the outward unit normals they are approached against."""
    normals = np.array([(math.cos(a), math.sin(a)) for a in np.asarray(angles, dtype=float)]).reshape(-1, 2)
    return radius * normals, normals


def _rectangle_point(s: np.ndarray, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Points and outward normals at arc lengths ``s`` along the rectangle of half sides ``a``
    (x) and ``b`` (y), from (a, 0) counter-clockwise."""
    perimeter = 4.0 * (a + b)
    s = np.mod(s, perimeter)
    edges = np.cumsum([b, 2 * a, 2 * b, 2 * a, b])  # ends of: right (upper half), top, left, bottom, right
    points, normals = np.zeros((s.size, 2)), np.zeros((s.size, 2))
    for i, t in enumerate(s):
        if t < edges[0]:
            points[i], normals[i] = (a, t), (1.0, 0.0)
        elif t < edges[1]:
            points[i], normals[i] = (a - (t - edges[0]), b), (0.0, 1.0)
        elif t < edges[2]:
            points[i], normals[i] = (-a, b - (t - edges[1])), (-1.0, 0.0)
        elif t < edges[3]:
            points[i], normals[i] = (-a + (t - edges[2]), -b), (0.0, -1.0)
        else:
            points[i], normals[i] = (a, -b + (t - edges[3])), (1.0, 0.0)
    return points, normals


def perimeter_arcs(n_followers: int, n_leaders: int, perimeter: float) -> np.ndarray:
    """Arc lengths (from the start) of every robot's grasp, followers first: the followers evenly
    spaced, the leaders at the middles of the gaps; with fewer than two followers, or more leaders
    than gaps, all evenly spaced. On a circle (``perimeter`` 2 pi) these are the radial layout's
    bearings (:meth:`coopenv.sim.SceneConfig.angles`)."""
    nf, nl = n_followers, n_leaders
    if nf >= 2 and nl <= nf:
        gaps = np.arange(nl) * (nf // max(nl, 1)) if nl else np.arange(0)
        return np.concatenate((perimeter * np.arange(nf) / nf, perimeter * (gaps + 0.5) / nf))
    return perimeter * np.arange(nf + nl) / (nf + nl)


def perimeter_slots(n_followers: int, n_leaders: int) -> tuple[int, np.ndarray]:
    """``(slots, taken)``: the perimeter cut into ``slots`` equal arcs and the slot of every robot,
    followers first. With an even number of followers the slots are ``n_followers + 2 n_leaders``:
    the leaders spread over the first half, the slot opposite each leader left empty, the followers
    in the rest, so every follower has one opposite it (their equal lifting forces put no moment on
    the object); with an odd number (no such symmetry) every robot gets a slot, evenly."""
    nf, nl = n_followers, n_leaders
    if nf % 2 == 0 and nl:
        slots = nf + 2 * nl
        half = slots // 2
        leaders = (np.arange(nl) * half) // nl
        empty = set(leaders.tolist()) | set((leaders + half).tolist())
        followers = np.array([k for k in range(slots) if k not in empty], dtype=int)
        return slots, np.concatenate((followers, leaders))
    slots = nf + nl
    leaders = (np.arange(nl) * slots) // max(nl, 1)
    followers = np.array([k for k in range(slots) if k not in set(leaders.tolist())], dtype=int)
    return slots, np.concatenate((followers, leaders)).astype(int)


#: a grasp this far (m, along the edges) from every corner is clear of it: the robots of two grasps
#: beside one corner stand apart (a youBot's base is 0.36 m wide)
CORNER_CLEARANCE = 0.2


def perimeter_grasps(size, inset: float, n_followers: int, n_leaders: int) -> tuple[np.ndarray, np.ndarray]:
    """``(points, normals)`` of the perimeter layout for a box of ``size``: (N, 2) grasp points on
    the rectangle ``inset`` in from the edges and their edges' outward normals, followers first.

    The robots take the slots of :func:`perimeter_slots`, equal arcs of the rectangle, slid along it
    by one of these offsets: the first leader (the first robot without one) at the middle of a long
    edge, then of a short edge (the paper's slab has its leader at an edge's middle, and followers at
    a beam's ends carry it best), then the offset that keeps the grasp nearest a corner farthest
    from it (the middle of the longest run of offsets between two that put a grasp on a corner).
    The first offset whose grasps all keep :data:`CORNER_CLEARANCE` wins, else the one whose
    nearest grasp is farthest from a corner."""
    a, b = float(size[0]) / 2.0 - inset, float(size[1]) / 2.0 - inset
    perimeter = 4.0 * (a + b)
    slots, taken = perimeter_slots(n_followers, n_leaders)
    arcs = perimeter * taken / slots
    corners = np.cumsum([b, 2 * a, 2 * b, 2 * a])
    on_corner = np.sort(np.mod(corners[None, :] - arcs[:, None], perimeter).ravel())
    gaps = np.diff(np.append(on_corner, on_corner[0] + perimeter))
    widest = int(np.argmax(gaps > gaps.max() - 1e-9))
    first = arcs[n_followers] if n_leaders else arcs[0]
    middles = {"right": 0.0, "top": b + a, "left": 2 * b + 2 * a, "bottom": 3 * b + 3 * a}  # arc of each middle
    edges = ("top", "bottom", "right", "left") if a >= b else ("right", "left", "top", "bottom")  # long ones first
    candidates = [middles[edge] - first for edge in edges]
    candidates.append(on_corner[widest] + gaps[widest] / 2.0)

    def clearance(offset: float) -> float:
        gap = np.abs(np.mod(arcs + offset, perimeter)[:, None] - corners[None, :])
        return float(np.minimum(gap, perimeter - gap).min())

    scores = [min(clearance(o), CORNER_CLEARANCE) for o in candidates]
    best = candidates[int(np.argmax(np.asarray(scores) > max(scores) - 1e-9))]
    return _rectangle_point(arcs + best, a, b)
