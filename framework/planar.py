"""Model no more than a scene needs: recognise a 3-D scene that lies in a plane."""
from __future__ import annotations

import numpy as np

from .constraints import Fixed
from .loads import BodyForce, Gravity, NodalForce, RotatingFrame


def planar_axis(model, atol=0.0):
    """The coordinate axis normal to a plane holding the whole scene, or None.

    Every reference and initial position and velocity must have a zero component along
    the axis, constraints must be fixed supports, and every load must lie in the plane (a
    rotating frame must spin about the axis itself). The last such axis is returned.
    """
    if model.dim != 3 or any(not isinstance(c, Fixed) for c in model.constraints):
        return None
    for k in (2, 1, 0):
        if any(np.max(np.abs(a[:, k]), initial=0.0) > atol for a in (model.X, model.x0, model.v0)):
            continue
        if all(_in_plane(ld, k) for ld in model.loads):
            return k
    return None


def _in_plane(load, k):
    if isinstance(load, Gravity):
        return load.g[k] == 0.0
    if isinstance(load, BodyForce):
        return load.b[k] == 0.0
    if isinstance(load, NodalForce):
        return bool(np.all(np.asarray(load.force)[..., k] == 0.0))
    if isinstance(load, RotatingFrame):
        axis = np.zeros(3)
        axis[k] = 1.0
        return abs(abs(float(load.axis @ axis)) - 1.0) < 1e-15 and (load.origin is None or load.origin[k] == 0.0)
    return False
