"""The vessel as one rigid body: its six motions, the points it carries, and its mooring stiffness.

The body's motion is ``q(t) = (x, y, z, roll, pitch, yaw)`` of a reference point (translations
in metres, rotations in degrees where a user gives them, radians inside), ramped in from
rest as every prescribed motion is (:class:`~cosserat_strings.framework.core.motion.Motion`).
A point at ``p`` (relative to the reference point) on the body is at

``x(t) = reference + (x, y, z)(t) + R(t) p``,   ``R = Rx(roll) Ry(pitch) Rz(yaw)``,

the rotation MoorDyn applies to its bodies (``Euler2Quat``: rotations about the fixed x, then
the body's y, then its z). Its velocity and acceleration follow from the derivatives of the
three factors in closed form.

:func:`body_stiffness` is the 6 x 6 restoring stiffness of the moorings on the body,
condensed from the converged static tangent onto the body's degrees of freedom.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ...framework.core.motion import Motion, PointStates, read_table

def _axis_factor(axis: int, a):
    """``R_axis(a)`` and its first two derivatives in ``a``, each (n, 3, 3), for angles ``a (n,)``."""
    c, s = np.cos(a), np.sin(a)
    n = a.size
    R, dR, ddR = (np.zeros((n, 3, 3)) for _ in range(3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]  # the plane the rotation turns
    R[:, axis, axis] = 1.0
    R[:, i, i], R[:, i, j], R[:, j, i], R[:, j, j] = c, -s, s, c
    dR[:, i, i], dR[:, i, j], dR[:, j, i], dR[:, j, j] = -s, -c, c, -s
    ddR[:, i, i], ddR[:, i, j], ddR[:, j, i], ddR[:, j, j] = -c, s, -s, -c
    return R, dR, ddR


def rotation_states(a, da, dda):
    """``R``, ``dR/dt`` and ``d2R/dt2`` (each (n, 3, 3)) for angles, rates and accelerations (n, 3)."""
    F = [_axis_factor(k, a[:, k]) for k in range(3)]
    prod = lambda A, B, C: np.einsum("nij,njk,nkl->nil", A, B, C)  # noqa: E731
    R = prod(F[0][0], F[1][0], F[2][0])
    first = [prod(*(F[m][1] if m == k else F[m][0] for m in range(3))) for k in range(3)]  # dR/da_k
    dR = sum(first[k] * da[:, k, None, None] for k in range(3))
    ddR = sum(first[k] * dda[:, k, None, None] for k in range(3))
    for k in range(3):
        for m in range(3):
            if k == m:
                H = prod(*(F[q][2] if q == k else F[q][0] for q in range(3)))
            else:
                H = prod(*(F[q][1] if q in (k, m) else F[q][0] for q in range(3)))
            ddR = ddR + H * (da[:, k] * da[:, m])[:, None, None]
    return R, dR, ddR


class RigidMotion:
    """The six motions of a body about ``reference``: sinusoids ``harmonics`` ``(dof, amplitude,
    period)`` (dof 0..5; rotations' amplitudes in degrees) and/or a table ``(times, q (n, 6))``
    (rotations in degrees), ramped in over ``ramp`` seconds."""

    def __init__(self, reference, harmonics=(), table=None, ramp=0.0):
        self.reference = np.asarray(reference, dtype=float)
        scale = np.array([1.0, 1.0, 1.0, np.pi / 180.0, np.pi / 180.0, np.pi / 180.0])
        harmonics = [(dof, amplitude * scale[int(dof)], period) for dof, amplitude, period in harmonics]
        if table is not None:
            table = (table[0], np.asarray(table[1], dtype=float) * scale)
        self.q = Motion(np.zeros(6), harmonics=harmonics, table=table, ramp=ramp)

    @classmethod
    def from_csv(cls, path, reference, ramp=0.0):
        """A table from a CSV of rows ``t, x, y, z, roll, pitch, yaw`` (metres and degrees; a
        header line is skipped)."""
        return cls(reference, table=read_table(path, 6, "rows t, x, y, z, roll, pitch, yaw (m, deg)"), ramp=ramp)

    def point(self, position) -> "BodyPoint":
        """The motion of the body's point now at ``position`` (the body at rest)."""
        return BodyPoint(self, np.asarray(position, dtype=float) - self.reference)


class BodyPoint(PointStates):
    """A point fixed on a :class:`RigidMotion` body, with the interface of a
    :class:`~cosserat_strings.framework.core.motion.Motion` (``states``, ``position``, ...)."""

    def __init__(self, body: RigidMotion, offset):
        self.body, self.offset = body, offset

    def states(self, times):
        q, dq, ddq = self.body.q.states(times)
        R, dR, ddR = rotation_states(q[:, 3:], dq[:, 3:], ddq[:, 3:])
        p = self.offset
        return (self.body.reference + q[:, :3] + R @ p, dq[:, :3] + dR @ p, ddq[:, :3] + ddR @ p)


def skew(v) -> np.ndarray:
    """The matrix of ``v x``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def body_stiffness(K, residual, nodes, positions, reference) -> np.ndarray:
    """The 6 x 6 restoring stiffness ``-d(F, M)/d(u, theta)`` of the moorings on a rigid body.

    ``K`` is the converged static tangent (CSR) over the free dofs and the body's point dofs,
    ``residual`` the residual there (at a body point: the force the body exerts on the lines),
    ``nodes`` the body's points' dof triples (rows of ``K``), ``positions`` their places and
    ``reference`` the point the moments are about. The lines are condensed onto the body's
    points by the Schur complement ``K* = K_bb - K_bf K_ff^-1 K_fb`` (their free dofs in
    equilibrium for any small body motion), mapped onto the body by ``dx_i = du + dtheta x p_i``
    (``p_i`` from the reference point), plus the change of the moments' lever arms under a
    rotation, ``sum_i skew(r_i) skew(p_i)`` with ``r_i`` the residual at point ``i``.
    """
    K = scipy.sparse.csr_matrix(K)
    body = np.asarray(nodes, dtype=np.intp).ravel()
    free = np.setdiff1d(np.arange(K.shape[0]), body)
    Kbb = K[body][:, body].toarray()
    if free.size:
        Kfb = K[free][:, body].toarray()
        Kbf = K[body][:, free]
        lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(K[free][:, free]))
        Kbb = Kbb - Kbf @ lu.solve(Kfb)
    p = np.asarray(positions, dtype=float) - np.asarray(reference, dtype=float)
    T = np.concatenate([np.hstack([np.eye(3), -skew(pi)]) for pi in p])  # (3 n_points, 6)
    out = T.T @ Kbb @ T
    r = np.asarray(residual, dtype=float)[body].reshape(-1, 3)
    out[3:, 3:] += sum(skew(ri) @ skew(pi) for ri, pi in zip(r, p))
    return out
