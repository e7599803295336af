"""The Cosserat-point string element (Rubin): one director per element.

Element ``I`` joins nodes ``r_I`` and ``r_{I+1}``; its director is
``d_I = r_{I+1} - r_I`` (eqn 3), its stretch ``a_I = |d_I| / D_I`` (eqn 25) and its
intrinsic director couple ``k_I = P g*(a_I) d_I / |d_I|`` (eqns 7, 26).
"""
from __future__ import annotations

import collections

import numpy as np

from ..framework.core import jit, registry
from ..framework.core.compiled import component
from ..framework.core.element_group import ElementGroup
from ..framework.core.errors import DomainError, InputError
from ..framework.core.linalg import SingularMatrixError
from ..materials import compiled as compiled_laws
from ..materials.base import Material


#: What the compiled kernels need of a string group; ``law`` is the law's record
#: (:class:`~cosserat_strings.materials.compiled.ClosedLaw`, ``TableLaw`` or ``FunctionLaw``).
StringData = collections.namedtuple("StringData", ["c0", "c1", "inv_D", "P", "law"])


@jit.jit
def _string_force(x, data, out):
    """The assembled internal force, compiled: ``k_I = P g*(a_I) d_I/|d_I|`` to ``-`` node I
    and ``+`` node I+1 (eqns 7, 26). :meth:`CosseratString.internal_force` is the reference."""
    dim = x.shape[1]
    for e in range(data.c0.size):
        i, j = data.c0[e], data.c1[e]
        l2 = 0.0
        for k in range(dim):
            d = x[j, k] - x[i, k]
            l2 += d * d
        if not l2 > 0.0:
            return e  # the director vanished (eqn 1c): the caller names the element
        length = np.sqrt(l2)
        s = data.P[e] * compiled_laws.law(data.law, length * data.inv_D[e])[0] / length
        for k in range(dim):
            f = s * (x[j, k] - x[i, k])
            out[i, k] -= f
            out[j, k] += f
    return -1


@jit.jit(inline=True)
def _string_element(x, data, e, fe, Ke):
    """Element ``e``'s force ``fe (2, dim)`` and tangent ``Ke (2 dim, 2 dim)``, compiled
    (:meth:`CosseratString.force_and_stiffness` is the reference): ``k = P g* d/|d|`` and
    ``dk/dd = P g*'/D e(x)e + (T/|d|)(I - e(x)e)``. False where the director vanished. The
    director is a 3-tuple of scalars (a planar model's third is 0), kept in registers."""
    dim = x.shape[1]
    i, j = data.c0[e], data.c1[e]
    d = (component(x, j, 0, dim) - component(x, i, 0, dim), component(x, j, 1, dim) - component(x, i, 1, dim),
         component(x, j, 2, dim) - component(x, i, 2, dim))
    l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    ok = l2 > 0.0
    l2 = l2 if ok else 1.0  # one return only: see jit's note on early returns
    length = np.sqrt(l2)
    g, dg = compiled_laws.law(data.law, length * data.inv_D[e])
    geo = data.P[e] * g / length
    axial = (data.P[e] * dg * data.inv_D[e] - geo) / l2
    for p in range(3):  # a constant trip count: unrolled
        if p >= dim:
            continue
        for q in range(3):
            if q >= dim:
                continue
            kd = axial * (d[p] * d[q])  # bitwise symmetric
            if p == q:
                kd += geo
            Ke[p, q] = kd
            Ke[dim + p, dim + q] = kd
            Ke[p, dim + q] = -kd
            Ke[dim + p, q] = -kd
        fe[1, p] = geo * d[p]
        fe[0, p] = -fe[1, p]
    return ok


@jit.jit
def _string_energy(x, data, D, out):
    """``psi_I = D_I P_I integral_1^{a_I} g*`` of every state of ``x (rows, n_nodes, dim)`` into
    ``out (rows, n_elems)``, compiled (:meth:`CosseratString.energy`'s numpy body is the
    reference); the first flat index ``row n_elems + element`` whose director vanished, or -1."""
    rows, dim, n = x.shape[0], x.shape[2], data.c0.size
    for r in range(rows):
        for e in range(n):
            i, j = data.c0[e], data.c1[e]
            l2 = 0.0
            for k in range(dim):
                d = x[r, j, k] - x[r, i, k]
                l2 += d * d
            if not l2 > 0.0:
                return r * n + e
            a = np.sqrt(l2) * data.inv_D[e]
            out[r, e] = D[e] * data.P[e] * compiled_laws.energy(data.law, a)
    return -1


@jit.jit
def _string_algorithmic_force(x0, x1, data, out):
    """The discrete gradient between ``x0`` and ``x1``, assembled, compiled
    (:meth:`CosseratString.algorithmic_force` is the reference): ``k = T_alg d_mid / (D a_bar)``
    with ``T_alg = P [psi(a1) - psi(a0)] / (a1 - a0)``, or ``P g*(a_bar)`` where the stretches
    nearly coincide, to ``-`` node I and ``+`` node I+1."""
    dim = x0.shape[1]
    for e in range(data.c0.size):
        i, j = data.c0[e], data.c1[e]
        l0, l1 = 0.0, 0.0
        for k in range(dim):
            d0, d1 = x0[j, k] - x0[i, k], x1[j, k] - x1[i, k]
            l0 += d0 * d0
            l1 += d1 * d1
        if not (l0 > 0.0 and l1 > 0.0):
            return e  # a director vanished (eqn 1c): the caller names the element
        a0, a1 = np.sqrt(l0) * data.inv_D[e], np.sqrt(l1) * data.inv_D[e]
        a_bar, da = 0.5 * (a0 + a1), a1 - a0
        if abs(da) <= 1e-7 * a_bar:
            T = data.P[e] * compiled_laws.law(data.law, a_bar)[0]
        else:
            T = data.P[e] * (compiled_laws.energy(data.law, a1) - compiled_laws.energy(data.law, a0)) / da
        s = 0.5 * T * data.inv_D[e] / a_bar
        for k in range(dim):
            f = s * ((x0[j, k] - x0[i, k]) + (x1[j, k] - x1[i, k]))
            out[i, k] -= f
            out[j, k] += f
    return -1


@jit.jit
def _string_reversed(x0, x1, data):
    """:meth:`CosseratString.reversed_element`, compiled."""
    dim = x0.shape[1]
    for e in range(data.c0.size):
        i, j = data.c0[e], data.c1[e]
        dot, de, ee = 0.0, 0.0, 0.0
        for k in range(dim):
            a, b = x0[j, k] - x0[i, k], x1[j, k] - x1[i, k]
            dot += a * b
            de += a * (b - a)
            ee += (b - a) * (b - a)
        if dot > 0.0:
            continue
        s = min(max(-de / max(ee, 1e-300), 0.0), 1.0)
        closest = 0.0
        for k in range(dim):
            a, b = x0[j, k] - x0[i, k], x1[j, k] - x1[i, k]
            c = a + s * (b - a)
            closest += c * c
        if not np.sqrt(closest) * data.inv_D[e] > 1e-2:
            return e
    return -1


@jit.jit
def _string_tangent(x, data, f, K):
    """Element forces and tangents of every element into ``f (n, 2, dim)``, ``K (n, 2 dim, 2 dim)``;
    the first element whose director vanished, or -1."""
    for e in range(data.c0.size):
        if not _string_element(x, data, e, f[e], K[e]):
            return e
    return -1


if jit.available():
    from numba import types
    from numba.extending import overload

    from ..framework.core.compiled import element_algorithmic_force, element_force, element_matrix, element_reversed

    def _is_string(data):
        return isinstance(data, types.BaseNamedTuple) and data.instance_class is StringData

    @overload(element_force)
    def _element_force(x, data, out):
        return (lambda x, data, out: _string_force(x, data, out)) if _is_string(data) else None

    @overload(element_algorithmic_force)
    def _element_algorithmic_force(x0, x1, data, out):
        return (lambda x0, x1, data, out: _string_algorithmic_force(x0, x1, data, out)) if _is_string(data) else None

    @overload(element_reversed)
    def _element_reversed(x0, x1, data):
        return (lambda x0, x1, data: _string_reversed(x0, x1, data)) if _is_string(data) else None

    @overload(element_matrix, inline="always")
    def _element_matrix(x, data, e, fe, Ke):
        return (lambda x, data, e, fe, Ke: _string_element(x, data, e, fe, Ke)) if _is_string(data) else None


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
    material : Material or str
        The law ``g*``, or the name of a registered one (``"linear"``).
    alpha : float or ndarray, shape (n_elems,)
        Director-inertia coefficient, any real >= 0 (eqn 16): 0 and 1 are the
        paper's choices, 3 gives lumped mass, 2 the fourth-order breathing ring.
    D : float or ndarray, shape (n_elems,), optional
        Reference lengths of the directors; by default ``|X_{I+1} - X_I|``.
    """

    name = "cosserat-string"
    description = "Rubin's Cosserat point for strings (director d = r_{I+1} - r_I, y11 = alpha/12)"
    n_nodes_e = 2
    symmetric = True  # hyperelastic: K is the Hessian of the strain energy
    isotropic_mass = True  # eqn (19): the local mass Kronecker'd with the identity
    compiled_algorithmic_force = True

    def __init__(self, conn, *, P, rho0, material: Material, alpha=1.0, D=None):
        super().__init__(conn)
        self.P = self._per_element("P", P, lambda v: v > 0, "a finite number > 0")
        self.rho0 = self._per_element("rho0", rho0, lambda v: v > 0, "a finite number > 0")
        self.alpha = self._per_element("alpha", alpha, lambda v: v >= 0,
                                 "a finite number >= 0 (alpha < 0 makes the mass indefinite)")
        self._D_given = None if D is None else self._per_element("D", D, lambda v: v > 0, "lengths > 0")
        if isinstance(material, str):
            material = registry.materials.get(material)()
        if not isinstance(material, Material):
            raise InputError("material", material, "a Material instance or a registered material name")
        self.material = material
        self.D = self._D_given
        self._local = None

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
        self._inv_D = 1.0 / self.D
        self._c0, self._c1 = self.conn[:, 0].copy(), self.conn[:, 1].copy()
        self._sequential = (len(X) == self.n_elems + 1 and np.array_equal(self._c0, np.arange(self.n_elems))
                            and np.array_equal(self._c1, self._c0 + 1))
        self._local = None

    # -- kinematics ----------------------------------------------------------------
    def director(self, x):
        """``d_I = r_{I+1} - r_I`` (eqn 3), shape (..., n_elems, dim) for x of shape (..., n_nodes, dim)."""
        if x.ndim == 2:
            if self._sequential:  # nodes 0..n in order: views, no gather
                return x[1:] - x[:-1]
            return x[self._c1] - x[self._c0]
        return np.take(x, self._c1, axis=-2) - np.take(x, self._c0, axis=-2)  # (take: 3-7x faster than [..., c, :])

    def _kinematics(self, x):
        d = self.director(x)
        length = np.sqrt(np.einsum("...i,...i->...", d, d))
        if not length.min() > 0:
            bad = int(np.flatnonzero(~(length > 0).ravel())[0] % self.n_elems)
            raise DomainError("stretch a <= 0 (the director vanished), eqn (1c)", element=bad)
        return d, length, length * self._inv_D, d / length[..., None]

    def stretch(self, x):
        """``a_I = |d_I| / D_I`` (eqn 25), shape (..., n_elems)."""
        d = self.director(x)
        length = np.sqrt(np.einsum("...i,...i->...", d, d))
        if not length.min() > 0:
            return self._kinematics(x)  # raises, naming the element
        return length * self._inv_D

    def tension(self, x):
        """``T_I = P g*(a_I)`` (eqn 26), shape (n_elems,)."""
        return self.P * self.material.response(self.stretch(x))[0]

    # -- kernels ---------------------------------------------------------------------
    def internal_force(self, x):
        d = self.director(x)
        length = np.sqrt(np.einsum("ei,ei->e", d, d))
        if not length.min() > 0:
            return self._kinematics(x)  # raises, naming the element
        T = self.P * self.material.response(length * self._inv_D)[0]
        f = np.empty((self.n_elems, 2, self.dim))
        np.multiply(d, (T / length)[:, None], out=f[:, 1])  # +k_I on r_{I+1} (eqns 7, 26)
        np.negative(f[:, 1], out=f[:, 0])
        return f

    def force_and_stiffness(self, x, out=None):
        """Internal force and tangent together (shared kinematics).

        ``out = (f, K)`` are optional preallocated arrays of the returned shapes; the
        assembler passes its own so that large chains allocate nothing per call. Laws with a
        compiled form take the compiled kernel (:func:`_string_tangent`); this numpy body
        is its reference.
        """
        data = self._compiled_data() if out is not None and self.n_elems >= 256 else None
        if data is not None:
            bad = _string_tangent(x, data, out[0], out[1])
            if bad >= 0:
                raise DomainError("stretch a <= 0 (the director vanished), eqn (1c)", element=int(bad))
            return out
        d, length, a, e = self._kinematics(x)
        g, dg = self.material.response(a)
        T = self.P * g
        n, dim = self.n_elems, self.dim
        f, K = out if out is not None else (np.empty((n, 2, dim)), np.empty((n, 2 * dim, 2 * dim)))
        k = np.multiply(e, T[:, None], out=f[:, 1])  # k_I = T e (eqns 7, 26)
        np.negative(k, out=f[:, 0])
        # dk/dd = P g*'/D e(x)e + (T/|d|)(I - e(x)e): the derivative of eqn (26) in d
        geo = T / length
        Kd = e[:, :, None] * e[:, None, :]
        Kd *= (self.P * dg / self.D - geo)[:, None, None]
        Kd.reshape(n, dim * dim)[:, ::dim + 1] += geo[:, None]
        K4 = K.reshape(n, 2, dim, 2, dim)
        K4[:, 0, :, 0] = Kd
        K4[:, 1, :, 1] = Kd
        np.negative(Kd, out=K4[:, 0, :, 1])
        K4[:, 1, :, 0] = K4[:, 0, :, 1]
        return f, K

    def stiffness(self, x):
        return self.force_and_stiffness(x)[1]

    def _local_mass(self):
        """``m_I/12 [[3+alpha, 3-alpha], [3-alpha, 3+alpha]]``, shape (n_elems, 2, 2), eqn (19)."""
        if self._local is None:
            c = self.m / 12.0
            local = np.empty((self.n_elems, 2, 2))
            local[:, 0, 0] = local[:, 1, 1] = c * (3.0 + self.alpha)
            local[:, 0, 1] = local[:, 1, 0] = c * (3.0 - self.alpha)
            self._local = local
        return self._local

    def compiled_force(self):
        return self._compiled_data()

    def _compiled_data(self):
        law = self.material.compiled()
        if law is None:
            return None
        return StringData(self._c0, self._c1, self._inv_D, self.P, law)

    def stiffness_scale(self):
        return float(np.max(self.P))

    def with_stiffness(self, factor):
        return CosseratString(self.conn, P=self.P * factor, rho0=self.rho0, material=self.material,
                              alpha=self.alpha, D=self.D if self._D_given is None else self._D_given)

    def force_roundoff(self, x):
        """``eps P (a |g*'(a)| + |g*(a)|)``: the stretch ``a = |d|/D`` carries a relative round-off
        ``eps``, which ``P g*`` multiplies; for a stiff cable (``P`` far above its tension) this
        floor is far above ``eps T``."""
        a = self.stretch(x)
        g, dg = self.material.response(a)
        return float(np.finfo(float).eps * np.max(self.P * (a * np.abs(dg) + np.abs(g))))

    def reversed_element(self, x0, x1):
        """A director that turned against itself within the step (``d0 . d1 <= 0``) on a straight
        path that comes within 1 % of the natural length ``D`` of zero: the element went through
        zero length (a spin of nearly half a turn in one step would read the same)."""
        d0, d1 = self.director(x0), self.director(x1)
        e = d1 - d0
        s = np.clip(-np.einsum("ei,ei->e", d0, e) / np.maximum(np.einsum("ei,ei->e", e, e), 1e-300), 0.0, 1.0)
        closest = np.linalg.norm(d0 + s[:, None] * e, axis=1)
        bad = np.flatnonzero(~(np.einsum("ei,ei->e", d0, d1) > 0.0) & ~(closest > 1e-2 * self.D))
        return int(bad[0]) if bad.size else -1

    def frequency_bound(self, x):
        """Closed form of the element eigenproblem: ``K_e = [[1, -1], [-1, 1]] (x) K_d`` and
        ``M_e = m/12 [[3+alpha, 3-alpha], [3-alpha, 3+alpha]] (x) I`` share the rigid and the
        stretching directions, so ``omega_max^2 = 2 lambda_max(K_d) / (m alpha / 6)`` with
        ``lambda(K_d)`` the axial ``P g*'/D`` and the transverse ``T/|d|``."""
        if np.any(self.alpha == 0):
            raise SingularMatrixError(f"element masses of {self.name} are singular")
        _, length, a, _ = self._kinematics(x)
        g, dg = self.material.response(a)
        lam = self.P * dg / self.D
        if self.dim > 1:
            lam = np.maximum(lam, self.P * g / length)
        return float((12.0 * lam / (self.m * self.alpha)).max())

    def singular_mass_note(self):
        if np.any(self.alpha == 0):
            return ("with alpha = 0 the zig-zag mode of each Cosserat point carries none; a free chain or a "
                    "closed ring with an even number of points is singular. Use alpha > 0")
        return ""

    def mass(self):
        """The local mass Kronecker'd with ``I_dim``, shape (n_elems, 2 dim, 2 dim)."""
        eye = np.eye(self.dim)
        return (self._local_mass()[:, :, None, :, None] * eye[None, None, :, None, :]).reshape(
            self.n_elems, 2 * self.dim, 2 * self.dim)

    def mass_times(self, acc):
        return np.einsum("eab,...ebd->...ead", self._local_mass(), acc[..., self.conn, :])

    def local_mass(self):
        return self._local_mass()

    def _algorithmic(self, x0, x1):
        d0, _, a0, _ = self._kinematics(x0)
        d1, l1, a1, e1 = self._kinematics(x1)
        a_bar = 0.5 * (a0 + a1)
        da = a1 - a0
        close = np.abs(da) <= 1e-7 * a_bar
        safe = np.where(close, 1.0, da)
        law = self.material
        g_bar, dg_bar = law.response(a_bar)
        g1 = law.response(a1)[0]
        T_alg = self.P * np.where(close, g_bar, (law.energy(a1) - law.energy(a0)) / safe)
        dT_da1 = np.where(close, 0.5 * self.P * dg_bar, (self.P * g1 - T_alg) / safe)
        return 0.5 * (d0 + d1), a_bar, e1, T_alg, dT_da1

    def algorithmic_force(self, x0, x1):
        """Simo-Tarnow discrete gradient: ``k = T_alg d_mid / (D a_bar)`` with
        ``T_alg = [psi(a1) - psi(a0)] / (D (a1 - a0))``, ``d_mid = (d0 + d1)/2``,
        ``a_bar = (a0 + a1)/2``; then ``k . (d1 - d0) = psi(a1) - psi(a0)`` exactly and
        ``k`` is parallel to ``d_mid`` (angular momentum is kept). Where the stretches
        nearly coincide, ``T_alg = P g*(a_bar)``."""
        d_mid, a_bar, _, T_alg, _ = self._algorithmic(x0, x1)
        k = (T_alg / (self.D * a_bar))[:, None] * d_mid
        return np.stack([-k, k], axis=1)

    def algorithmic_tangent(self, x0, x1):
        """``d f_alg / d x1`` (not symmetric), shape (n_elems, 2 dim, 2 dim)."""
        d_mid, a_bar, e1, T_alg, dT = self._algorithmic(x0, x1)
        D = self.D
        coef = dT / (D * D * a_bar) - T_alg / (2.0 * D * D * a_bar * a_bar)
        Kd = coef[:, None, None] * d_mid[:, :, None] * e1[:, None, :]
        Kd.reshape(self.n_elems, -1)[:, ::self.dim + 1] += (T_alg / (2.0 * D * a_bar))[:, None]
        K = np.empty((self.n_elems, 2, self.dim, 2, self.dim))
        K[:, 0, :, 0] = K[:, 1, :, 1] = Kd
        K[:, 0, :, 1] = K[:, 1, :, 0] = -Kd
        return K.reshape(self.n_elems, 2 * self.dim, 2 * self.dim)

    def energy(self, x):
        """``psi_I = D_I P integral_1^{a_I} g*`` (consistent with eqn 13), shape (..., n_elems).
        Many states at once (``x`` of shape (rows, n_nodes, dim), the recorded states of a run)
        take the compiled kernel where the law has one (:func:`_string_energy`); this numpy
        body is its reference."""
        data = self._compiled_data() if x.ndim == 3 and x.shape[0] >= 4 else None
        if data is not None:
            out = np.empty((x.shape[0], self.n_elems))
            bad = _string_energy(np.ascontiguousarray(x, dtype=float), data, self.D, out)
            if bad >= 0:
                raise DomainError("stretch a <= 0 (the director vanished), eqn (1c)", element=int(bad % self.n_elems))
            return out
        return self.D * self.P * self.material.energy(self.stretch(x))

    def distributed_load(self, b, t=0.0):
        """A uniform load per unit length gives ``f_I = b D_I`` and ``l_I = 0``: ``f_I/2`` to each end (A6h, i)."""
        b = np.broadcast_to(np.asarray(b, dtype=float), (self.n_elems, self.dim))
        half = 0.5 * self.D[:, None] * b
        return np.stack([half, half], axis=1)

    def check(self, x):
        """A string carries no compression: elements with ``T < 0`` make an equilibrium spurious
        (an inverted arch standing on compressed elements, say)."""
        T = self.tension(x)
        scale = max(float(np.abs(self.P).max()), 1e-300)
        bad = np.flatnonzero(T < -1e-9 * scale)
        if not bad.size:
            return []
        return [f"{bad.size} of {self.n_elems} elements in compression (min tension {T.min():.4g} at "
                f"element {int(np.argmin(T))}): a string cannot carry compression, so this equilibrium "
                "is spurious (e.g. an inverted arch)"]

    def unstable_response(self, x):
        """The first recorded state where the law decreases, ``dg*/da < 0`` (the tension falls as
        the string stretches: a negative axial stiffness), at the stretches the run reached."""
        a = self.stretch(x).reshape(len(x), self.n_elems)
        with np.errstate(all="ignore"):
            dg = np.asarray(self.material.response(a.ravel())[1], dtype=float).reshape(a.shape)
        bad = np.argwhere(dg < 0)
        if not bad.size:
            return None
        row, e = (int(k) for k in bad[0])
        return row, e, (f"the law g*(a) decreases at the stretch a = {a[row, e]:.6g} (dg*/da = {dg[row, e]:.4g}): "
                        "the tension falls as the string stretches, a negative stiffness with no stable motion; "
                        "give a law whose g* does not decrease over the stretches the run reaches")

    def cell_data(self, x):
        d, length, a, e = self._kinematics(x)
        return {"stretch": a, "tension": self.P * self.material.response(a)[0], "director": d}
