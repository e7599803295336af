"""Model no more than a scene needs: recognise a 3-D scene that lies in a plane."""
from __future__ import annotations

import numpy as np

from ..core.constraints import Fixed


def planar_axis(model, atol=0.0):
    """The coordinate axis normal to a plane holding the whole scene, or None.

    Every reference and initial position and velocity must have a zero component along
    the axis, constraints must be fixed supports, and every load must keep the scene in
    the plane (each load type answers :meth:`Load.in_plane` itself). The last such axis
    is returned.
    """
    if model.dim != 3 or any(not isinstance(c, Fixed) for c in model.constraints):
        return None
    for k in (2, 1, 0):
        if any(np.max(np.abs(a[:, k]), initial=0.0) > atol for a in (model.X, model.x0, model.v0)):
            continue
        if all(ld.in_plane(k) for ld in model.loads):
            return k
    return None
