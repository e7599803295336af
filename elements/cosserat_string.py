"""The Cosserat-point string element (Rubin): one director per element.

Element ``I`` joins nodes ``r_I`` and ``r_{I+1}``; its director is
``d_I = r_{I+1} - r_I`` (eqn 3), its stretch ``a_I = |d_I| / D_I`` (eqn 25) and its
intrinsic director couple ``k_I = P g*(a_I) d_I / |d_I|`` (eqns 7, 26).
"""
from __future__ import annotations

import numpy as np

from framework.element_group import ElementGroup
from framework.errors import DomainError, InputError
from framework.material import Material




class CosseratString(ElementGroup):
    """Chain of Cosserat points with director inertia ``y11 = alpha/12``.

    Parameters
    ----------
    conn : array_like of int, shape (n_elems, 2)
        The two end nodes of each Cosserat point.
    P : float or ndarray, shape (n_elems,)
        Stiffness, units of force: ``T = P g*(a)`` (eqn A9).
    rho0 : float or ndarray, shape (n_elems,)
        Mass per unit reference length.
    material : Material
        The law ``g*``.
    alpha : float or ndarray, shape (n_elems,)
        Director-inertia coefficient, any real >= 0 (eqn 16): 0 and 1 are the
        paper's choices, 3 gives lumped mass, 2 the fourth-order breathing ring.
    D : float or ndarray, shape (n_elems,), optional
        Reference lengths of the directors; by default ``|X_{I+1} - X_I|``.
    """

    name = "cosserat-string"
    description = "Rubin's Cosserat point for strings (director d = r_{I+1} - r_I, y11 = alpha/12)"
    n_nodes_e = 2

    def __init__(self, conn, *, P, rho0, material: Material, alpha=1.0, D=None):
        super().__init__(conn)
        self.P = self._field("P", P, lambda v: v > 0, "a finite number > 0")
        self.rho0 = self._field("rho0", rho0, lambda v: v > 0, "a finite number > 0")
        self.alpha = self._field("alpha", alpha, lambda v: v >= 0,
                                 "a finite number >= 0 (alpha < 0 makes the mass indefinite)")
        self._D_given = None if D is None else self._field("D", D, lambda v: v > 0, "lengths > 0")
        if not isinstance(material, Material):
            raise InputError("material", material, "a Material instance (see materials/)")
        self.material = material
        self.D = self._D_given

    def _field(self, name, value, ok, expected):
        n = self.n_elems
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(name, value, expected) from None
        scalar = arr.ndim == 0
        if scalar:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise InputError(name, f"array of shape {arr.shape}", f"a scalar or an array of shape ({n},)")
        bad = np.flatnonzero(~(np.isfinite(arr) & ok(arr)))
        if bad.size:
            raise InputError(name if scalar else f"{name}[{bad[0]}]", float(arr[bad[0]]), expected)
        return arr

    def setup(self, X):
        super().setup(X)
        if self._D_given is None:
            D = np.linalg.norm(X[self.conn[:, 1]] - X[self.conn[:, 0]], axis=1)
            bad = np.flatnonzero(D <= 0)
            if bad.size:
                raise InputError("X", f"coincident nodes of element {bad[0]}",
                                 "distinct end nodes (or give D explicitly)")
            self.D = D
        self.m = self.rho0 * self.D  # eqn (15a)
        self._local = None

    # -- kinematics ----------------------------------------------------------------
    def director(self, x):
        """``d_I = r_{I+1} - r_I`` (eqn 3), shape (n_elems, dim)."""
        return x[self.conn[:, 1]] - x[self.conn[:, 0]]

    def _kinematics(self, x):
        d = self.director(x)
        length = np.sqrt(np.einsum("ei,ei->e", d, d))
        bad = np.flatnonzero(~(length > 0))
        if bad.size:
            raise DomainError("stretch a <= 0 (the director vanished), eqn (1c)", element=int(bad[0]))
        a = length / self.D
        return d, length, a, d / length[:, None]

    def stretch(self, x):
        """``a_I = |d_I| / D_I`` (eqn 25), shape (n_elems,)."""
        return self._kinematics(x)[2]

    def tension(self, x):
        """``T_I = P g*(a_I)`` (eqn 26), shape (n_elems,)."""
        return self.P * self.material.response(self.stretch(x))[0]

    # -- kernels ---------------------------------------------------------------------
    def _couple(self, x):
        d, length, a, e = self._kinematics(x)
        g, dg = self.material.response(a)
        T = self.P * g
        k = T[:, None] * e  # eqns (7), (26)
        return d, length, a, e, T, dg, k

    def internal_force(self, x):
        k = self._couple(x)[-1]
        return np.stack([-k, k], axis=1)  # d psi / d r_I = -k_I, d psi / d r_{I+1} = +k_I

    def force_and_stiffness(self, x):
        d, length, a, e, T, dg, k = self._couple(x)
        ee = e[:, :, None] * e[:, None, :]
        geo = T / length
        Kd = (self.P * dg / self.D - geo)[:, None, None] * ee
        Kd[:, range(self.dim), range(self.dim)] += geo[:, None]
        K = np.empty((self.n_elems, 2, self.dim, 2, self.dim))
        K[:, 0, :, 0] = Kd
        K[:, 1, :, 1] = Kd
        K[:, 0, :, 1] = -Kd
        K[:, 1, :, 0] = -Kd
        return np.stack([-k, k], axis=1), K.reshape(self.n_elems, 2 * self.dim, 2 * self.dim)

    def stiffness(self, x):
        return self.force_and_stiffness(x)[1]

    def _local_mass(self):
        """``m_I/12 [[3+alpha, 3-alpha], [3-alpha, 3+alpha]]``, shape (n_elems, 2, 2), eqn (19)."""
        if getattr(self, "_local", None) is None:
            c = self.m / 12.0
            local = np.empty((self.n_elems, 2, 2))
            local[:, 0, 0] = local[:, 1, 1] = c * (3.0 + self.alpha)
            local[:, 0, 1] = local[:, 1, 0] = c * (3.0 - self.alpha)
            self._local = local
        return self._local

    def mass(self):
        """The local mass Kronecker'd with ``I_dim``, shape (n_elems, 2 dim, 2 dim)."""
        eye = np.eye(self.dim)
        return (self._local_mass()[:, :, None, :, None] * eye[None, None, :, None, :]).reshape(
            self.n_elems, 2 * self.dim, 2 * self.dim)

    def mass_times(self, acc):
        return np.einsum("eab,ebd->ead", self._local_mass(), acc[self.conn])

    def energy(self, x):
        """``psi_I = D_I P integral_1^{a_I} g*`` (consistent with eqn 13), shape (n_elems,)."""
        return self.D * self.P * self.material.energy(self.stretch(x))

    def distributed_load(self, b, t=0.0):
        """A uniform load per unit length gives ``f_I = b D_I`` and ``l_I = 0``: ``f_I/2`` to each end (A6h, i)."""
        b = np.broadcast_to(np.asarray(b, dtype=float), (self.n_elems, self.dim))
        half = 0.5 * self.D[:, None] * b
        return np.stack([half, half], axis=1)

    def cell_data(self, x):
        d, length, a, e, T, dg, k = self._couple(x)
        return {"stretch": a, "tension": T, "director": d}
