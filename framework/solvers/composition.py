"""Higher-order explicit integration: symmetric splittings of the kick-drift step.

The Hamiltonian of a model without dissipation is separable, with a constant mass
matrix and a potential in the positions only, so a step can be split into kicks
``v += b_i dt M^-1 F(x)`` and drifts ``x += a_i dt v``, in the palindromic sequence
``b_0, a_1, b_1, ..., a_m, b_m``. Compositions of the velocity-Verlet step with weights
``w_i`` (Yoshida 1990; Suzuki 1990) are the special case ``a_i = w_i``,
``b_i = (w_i + w_(i+1)) / 2``; optimised splittings (Blanes and Moan 2002) choose the
``a_i`` and ``b_i`` freely and reach the same order with a far smaller error constant.
All are symplectic: no energy drift over long runs, and angular momentum kept exactly
by each substep. The consistent mass (any director inertia alpha) is factorised once;
a step costs one force evaluation and one back-substitution per drift (the last kick
of a step and the first of the next share an evaluation). Coefficients are data.

Where numba is installed, every element group provides a compiled force and the loads
are constant, whole runs between records go through one compiled loop
(:mod:`.compiled`); the numpy step below is its reference.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..core.errors import DomainError
from ..core.linalg import CyclicBanded, factorize_cyclic
from .base import TimeIntegrator


def verlet_splitting(weights) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``(kicks, drifts)`` of the composition of velocity-Verlet steps with ``weights``."""
    w = tuple(float(c) for c in weights)
    kicks = (0.5 * w[0], *(0.5 * (a + b) for a, b in zip(w[:-1], w[1:])), 0.5 * w[-1])
    return kicks, w


def stability_interval(weights=None, *, kicks=None, drifts=None) -> float:
    """The largest ``omega dt`` for which the splitting (``kicks``, ``drifts``), or the
    composition with ``weights``, is stable on ``x'' = -omega^2 x``."""
    if weights is not None:
        kicks, drifts = verlet_splitting(weights)

    def stable(z):
        T = np.array([[1.0, 0.0], [-kicks[-1] * z, 1.0]])  # (x, v) with omega = 1
        for b, a in zip(kicks[-2::-1], drifts[::-1]):  # T = K_m D_m K_(m-1) ... D_1 K_0
            T = T @ np.array([[1.0, a * z], [0.0, 1.0]]) @ np.array([[1.0, 0.0], [-b * z, 1.0]])
        return abs(np.trace(T)) < 2.0 - 1e-12

    z, step = 0.0, 0.01
    while stable(z + step) and z < 20.0:
        z += step
    lo, hi = z, z + step
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if all(stable(mid * f) for f in (0.25, 0.5, 0.75, 1.0)) else (lo, mid)
    return lo


def triple_jump(order: int) -> tuple:
    """Yoshida's triple-jump weights of an even ``order`` from the order-2 step."""
    w = (1.0,)
    for p in range(2, order, 2):
        a = 1.0 / (2.0 - 2.0 ** (1.0 / (p + 1)))
        b = 1.0 - 2.0 * a
        w = tuple(a * x for x in w) + tuple(b * x for x in w) + tuple(a * x for x in w)
    return w


class _StabilityFactor:
    """A composition's ``stability_factor``, its stability interval over central difference's 2,
    found on first use (a scan of ``omega dt``: 10-15 ms a class, which every import paid)."""

    def __get__(self, obj, cls):
        value = cls.__dict__.get("_stability_factor")
        if value is None:
            value = stability_interval(kicks=cls.kicks, drifts=cls.drifts) / 2.0
            cls._stability_factor = value
        return value


class Composition(TimeIntegrator):
    """A symmetric splitting: ``kicks`` ``(b_0, ..., b_m)`` and ``drifts`` ``(a_1, ..., a_m)``,
    each summing to 1, palindromic. A subclass gives either both, or the ``weights`` of a
    composition of velocity-Verlet steps, from which they follow."""

    registered = False
    explicit = True
    weights: ClassVar[tuple[float, ...] | None] = (1.0,)
    kicks: ClassVar[tuple[float, ...]] = (0.5, 0.5)
    drifts: ClassVar[tuple[float, ...]] = (1.0,)
    stages: ClassVar[int] = 1  # force evaluations a step
    stability_factor = _StabilityFactor()

    def __init_subclass__(cls, **kwargs):
        if "drifts" not in cls.__dict__:
            cls.kicks, cls.drifts = verlet_splitting(cls.weights)
        else:
            cls.weights = None
        kicks, drifts = np.asarray(cls.kicks), np.asarray(cls.drifts)
        if not (kicks.size == drifts.size + 1 and abs(kicks.sum() - 1) < 1e-12 and abs(drifts.sum() - 1) < 1e-12
                and np.allclose(kicks, kicks[::-1], rtol=0, atol=1e-14)
                and np.allclose(drifts, drifts[::-1], rtol=0, atol=1e-14)):
            raise TypeError(f"{cls.__name__}: kicks (m + 1) and drifts (m) must each sum to 1 and be palindromic")
        cls.stages = drifts.size
        super().__init_subclass__(**kwargs)

    def mass_factor(self):
        """The consistent mass, factorised once as banded plus corners (closed rings); an
        isotropic mass over whole free nodes is factorised as its scalar part ``M_s``."""
        if self._mass_lu is None:
            scalar = self._scalar_mass()
            if scalar is None:
                return super().mass_factor()
            self._mass_lu = _Isotropic(scalar, self.model.dim)
        return self._mass_lu

    def _scalar_mass(self):
        """The factor of ``M_s`` where ``M = M_s (x) I_dim`` over whole free nodes, else None."""
        Ms = self.asm.scalar_mass()
        return None if Ms is None else factorize_cyclic(Ms, symmetric=True)

    def _start(self):
        super()._start()
        self._fast = self._compiled_route()

    # -- the numpy reference ----------------------------------------------------------------
    def _numpy_step(self, t1):
        m = self.model
        dt = t1 - self.t
        q, w, a = m.free_part(self.x).copy(), m.free_part(self.v).copy(), m.free_part(self.acc)
        tau = self.t
        for k, (b, c) in enumerate(zip(self.kicks, self.drifts)):
            w += b * dt * a
            q += c * dt * w
            tau = t1 if k == self.stages - 1 else tau + c * dt
            xp, vp, ap = m.prescribed(tau)
            x = m.expand(q, xp)
            a = self.acceleration(x, tau, ap)
        w += self.kicks[-1] * dt * a
        self.x, self.v, self.acc = x, m.expand(w, vp), m.expand(a, ap)
        self.t = t1

    # -- the compiled route -----------------------------------------------------------------
    def _compiled_route(self):
        """``(run, kdata, f_ext, mass, free_nodes)`` when the whole step compiles, else None: whole
        free nodes, fixed supports, constant loads, one group with a compiled force, an
        isotropic mass with a banded Cholesky factor."""
        m = self.model
        compiled = self.compiled_force()
        lu = self.mass_factor()
        if compiled is None or not isinstance(lu, _Isotropic):
            return None  # the compiled route solves whole free nodes with the scalar mass
        mass = lu.scalar.compiled() if isinstance(lu.scalar, CyclicBanded) else None
        if mass is None:
            return None
        from .compiled import composition_run

        f_ext = m.free_part(self.asm.external_force(self.x, 0.0)).reshape(-1, m.dim).copy()
        return composition_run, compiled, f_ext, mass, m.free[::m.dim] // m.dim

    def _step_impl(self):
        allowed = self.steps_allowed()
        if self._fast is not None and allowed > 1:  # the steps up to the next one wanted, compiled
            taken = self.n_steps - self.step_index
            if allowed >= taken:
                self._fast_run(taken, self.dt, self.t_end - (self.n_steps - 1) * self.dt)
                self.t = self.t_end
                return taken
            self._fast_run(allowed, self.dt, self.dt)
            self.t = (self.step_index + allowed) * self.dt
            return allowed
        t1 = self.next_time()
        if self._fast is None:
            self._numpy_step(t1)
        else:
            self._fast_run(1, t1 - self.t, t1 - self.t)
            self.t = t1
        self.check_energy()
        return 1

    def _fast_run(self, n_steps, dt, last):
        """``n_steps`` compiled steps, of ``dt`` but the last, of ``last`` (it lands on ``t_end``);
        the states it passes at recorded steps are recorded. Energy growth is then checked at
        the recorded states when the run ends (``checks_records``), and a non-finite state by
        the driver after the batch."""
        run, kdata, f_ext, mass, free_nodes = self._fast
        self.x, self.v, self.acc = self.x.copy(), self.v.copy(), self.acc.copy()
        first = self.step_index
        every = self.record_every if n_steps > 1 else 10**18
        rows = (first + n_steps) // every - first // every
        rec = np.empty((rows, 3) + self.x.shape)
        failed = run((self.x, self.v, self.acc),
                     (np.asarray(self.kicks, dtype=float), np.asarray(self.drifts, dtype=float)),
                     (float(dt), int(n_steps), int(every), int(first), float(last)), (free_nodes, kdata, f_ext, mass),
                     rec)
        if failed:
            self.t = (first + failed) * dt
            raise DomainError("a state left an element's domain, or an element reversed within the step "
                              f"(a director through zero length, stretch a = 0, eqn 1c){self._hint()}",
                              step=first + failed)
        self.counters.n_fev += self.stages * n_steps  # as the numpy route counts them
        self.counters.n_solve += self.stages * n_steps
        steps = (first // every + 1 + np.arange(rows)) * every
        self.recorder.extend(np.minimum(steps * self.dt, self.t_end), rec)
        self.checks_records = True


class _Isotropic:
    """Solves with ``M = M_s (x) I_dim`` through the factor of the scalar ``M_s``."""

    def __init__(self, scalar, dim):
        self.scalar, self.dim = scalar, dim
        self.kind = f"isotropic-{scalar.kind}"

    def solve(self, b):
        return self.scalar.solve(b.reshape(-1, self.dim)).reshape(-1)


class CentralDifference(Composition):
    """Explicit central difference, Newmark's beta = 0, gamma = 1/2: stable for dt <= 2/omega_max,
    second order. Its recurrence is the velocity-Verlet step (one kick-drift-kick, one force
    evaluation a step), so it is the composition of a single Verlet step and runs on the same
    compiled loop as the higher-order splittings."""

    name = "central-difference"
    description = "explicit, stable for dt <= 2/omega_max, second order"
    order = 2
    weights = (1.0,)


class Yoshida4(Composition):
    """Yoshida's fourth-order triple jump: 3 force evaluations a step, symplectic, explicit."""

    name = "yoshida-4"
    description = "explicit symplectic composition (Yoshida triple jump): fourth order, 3 stages"
    order = 4
    weights = triple_jump(4)


class Suzuki4(Composition):
    """Suzuki's fractal (5-stage) fourth-order composition: a wider stability interval per
    evaluation and a smaller error constant than the triple jump."""

    name = "suzuki-4"
    description = "explicit symplectic composition (Suzuki fractal): fourth order, 5 stages"
    order = 4
    _p = 1.0 / (4.0 - 4.0 ** (1.0 / 3.0))
    weights = (_p, _p, 1.0 - 4.0 * _p, _p, _p)


class Yoshida6(Composition):
    """Yoshida's sixth-order composition (solution A): 7 force evaluations a step."""

    name = "yoshida-6"
    description = "explicit symplectic composition (Yoshida, solution A): sixth order, 7 stages"
    order = 6
    _w = (0.784513610477560, 0.235573213359357, -1.17767998417887)
    weights = (*_w, 1.0 - 2.0 * sum(_w), *_w[::-1])


class BlanesMoan4(Composition):
    """Blanes and Moan's optimised fourth-order splitting for ``x'' = M^-1 F(x)`` (SRKN_6^b,
    J. Comput. Appl. Math. 142, 2002): 6 force evaluations a step, a stability interval of
    3.13 (0.52 per evaluation, as Suzuki's), and a phase error constant about 70 times
    below Suzuki's, so that at a step near the stability limit the time error is small."""

    name = "blanes-moan-4"
    description = "explicit symplectic splitting (Blanes-Moan SRKN6b): fourth order, 6 stages, small error constant"
    order = 4
    _b = (0.0792036964311957, 0.353172906049774, -0.0420650803577195)
    _a = (0.209515106613362, -0.143851773179818)
    kicks = (*_b, 1.0 - 2.0 * sum(_b), *_b[::-1])
    drifts = (*_a, 0.5 - sum(_a), 0.5 - sum(_a), *_a[::-1])
