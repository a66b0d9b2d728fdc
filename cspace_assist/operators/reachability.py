"""Whether a task can be completed under a set of control modes: the study's check.

A study trial locks the operator to a condition's modes (`cspace_assist.core.study_io`), and a
trial that cannot be completed under them measures nothing. On the task's C-space map:

- C-space control, or joint control (a joint at a time: a staircase of face moves between
  cells), completes the task when a free component joins S and T (`CSpaceMap.path_exists`).
- Tip control alone keeps the elbow as it bends (`OperatorSession.request_tip`) and the
  endpoint `TIP_REACH_MARGIN` inside the outer reach (for three links: the wrist inside links
  1 and 2's, the tip's orientation turning too), so it moves the arm within one band of
  elbow angles: ``theta2`` in ``[theta_min, pi]`` with the elbow down (``sin theta2 >= 0``,
  `elbow_of_config`), ``[pi, 2 pi - theta_min]`` with it up, ``theta_min`` the elbow angle
  of the endpoint at the margin. Within a band the endpoint determines the arm, so tip
  control completes the task when the target lies within the reach tolerance of the
  start's band and a free component of the band joins them.

`completion_problem` says why a task cannot be completed, or None.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.arm import elbow_of_config
from ..core.cspace_map import CSpaceMap, cell_centres, compute_cspace, label_on_torus
from ..core.scene import REACH_TOLERANCE, Scene, target_configs
from ..core.torus import TWO_PI
from .tip_control import TIP_REACH_MARGIN

__all__ = ["completion_problem", "tip_band"]


def tip_band(scene: Scene, elbow: str) -> tuple[float, float]:
    """Return the interval of ``theta2`` (radians, within ``[0, 2 pi]``) tip control keeps.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> low, high = tip_band(load_scene("paper-fig3"), "down")  # sin theta2 >= 0
    >>> round(low, 3), round(high, 3)
    (0.285, 3.142)
    """
    arm = scene.arm  # three links: the wrist's reach, links 1 and 2 (the orientation turns)
    limit = (arm.l1 + arm.l2) * (1.0 - TIP_REACH_MARGIN)
    cos_min = (limit**2 - arm.l1**2 - arm.l2**2) / (2 * arm.l1 * arm.l2)
    low = math.acos(max(-1.0, min(1.0, cos_min)))
    return (low, math.pi) if elbow == "down" else (math.pi, TWO_PI - low)


def completion_problem(scene: Scene, modes: tuple[str, ...],
                       cmap: CSpaceMap | None = None) -> str | None:
    """Return why the task cannot be completed under the control ``modes``, or None.

    Parameters
    ----------
    scene : Scene
        A two- or three-link task.
    modes : tuple of str
        Of ``"cspace"``, ``"joint"``, ``"tip"``.
    cmap : CSpaceMap, optional
        The scene's map, if computed already (the default resolution otherwise).
    """
    cmap = compute_cspace(scene) if cmap is None else cmap
    if not cmap.path_exists:
        return "no collision-free path joins S and T"
    if "cspace" in modes or "joint" in modes:
        return None
    start = np.asarray(scene.start.config, dtype=float)
    elbow = elbow_of_config(start)
    low, high = tip_band(scene, elbow)
    theta2 = cell_centres(cmap.resolution)
    band = (theta2 >= low) & (theta2 <= high)
    along_theta2 = (1, -1) + (1,) * (cmap.dof - 2)
    labels = label_on_torus(~cmap.occupied & band.reshape(along_theta2))
    starts = _labels_near(cmap, labels, start)
    why = (f"the target needs the elbow {'straighter' if low > 0 else 'otherwise'} than tip "
           f"control keeps it (elbow {elbow}, theta2 kept in [{low:.3f}, {high:.3f}] rad)")
    for target in target_configs(scene):
        t2 = float(np.mod(target[1], TWO_PI))
        # The band's nearest elbow angle, round the circle (theta2 = 0 is 2 pi too).
        nearest, t2 = min(((min(max(a, low), high), a) for a in (t2 - TWO_PI, t2, t2 + TWO_PI)),
                          key=lambda pair: abs(pair[0] - pair[1]))
        if abs(nearest - t2) > REACH_TOLERANCE:
            if (math.sin(t2) >= 0) != (elbow == "down") and abs(math.sin(t2)) > 1e-9:
                why = (f"the target needs the other elbow ({'down' if elbow == 'up' else 'up'}; "
                       f"tip control keeps the start's, {elbow})")
            continue
        if starts & _labels_near(cmap, labels, np.array([target[0], nearest, *target[2:]])):
            return None
        why = f"no way with the elbow kept {elbow} joins S and T round the obstacles"
    return why


def _labels_near(cmap: CSpaceMap, labels: np.ndarray, q: np.ndarray) -> set[int]:
    """Return the band components of ``q``'s cell and its neighbours (8, or 26 in 3-D)."""
    n = cmap.resolution
    cell = cmap.cell_of(q)
    near = labels[np.ix_(*[(c + np.arange(-1, 2)) % n for c in cell])]
    return {int(x) for x in near[near > 0]}
