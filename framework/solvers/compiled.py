"""Compiled kernels of the explicit integrators (numba, where installed).

Each is the compiled twin of a numpy route that stays the reference: the tests hold
the two to round-off. Element groups plug their compiled force in through the
:func:`element_force` stub (a numba overload per data type), so a new group needs no
edit here.
"""
from __future__ import annotations

import numpy as np

from ..core import jit
from ..core.compiled import (add_step_system_into, element_algorithmic_force, element_force, element_reversed,
                             literal_unroll, step_buffers)
from ..core.linalg import band_cholesky_solve, band_lu_factor, band_lu_solve


@jit.jit
def cyclic_solve(mass, b, z):
    """:class:`~cosserat_strings.framework.core.linalg.CyclicBanded` solve in place for every
    column of ``b (n, m)``: ``mass = (cb, inv, cols, Y, S, spans)`` (``inv = 1 / cb[0]``, column
    ``i`` of ``Y`` nonzero in rows ``spans[i]``); ``z (r, m)`` is work space."""
    cb, inv, cols, Y, S, spans = mass
    band_cholesky_solve(cb, inv, b)
    r = cols.size
    if r == 0:
        return
    m = b.shape[1]
    z[:] = 0.0
    for i in range(r):
        for j in range(r):
            for q in range(m):
                z[i, q] += S[i, j] * b[cols[j], q]
    for i in range(r):
        for k in range(spans[i, 0], spans[i, 1]):
            c = Y[k, i]
            for q in range(m):
                b[k, q] -= c * z[i, q]


@jit.jit(inline=True)
def _predict(x, v, acc, acc_prev, dt, beta, gamma):
    """Newmark's predictors of one dof, and Newton's start: the acceleration extrapolated
    linearly from the last two steps (only the starting point; the answer is the same)."""
    x_pred = x + dt * v + dt * dt * (0.5 - beta) * acc
    return x_pred, v + dt * (1.0 - gamma) * acc, x_pred + dt * dt * beta * (2.0 * acc - acc_prev)


@jit.jit(inline=True)
def _copy(dst, src):
    """``dst[:] = src`` for 1-D arrays, as a loop: numba's slice copy compiles its shape-mismatch
    message (string formatting), seconds of compiling on an empty cache."""
    for i in range(src.size):
        dst[i] = src[i]


@jit.jit(inline=True)
def _record(rec, row, due, x, v, acc):
    """Copy the state into row ``row`` of ``rec`` where ``due`` (and room is left); the next row.
    (Loops, not slices: a slice assignment allocates where it cannot rule out overlap.)"""
    if due and row < rec.shape[0]:
        for i in range(x.shape[0]):
            for q in range(x.shape[1]):
                rec[row, 0, i, q] = x[i, q]
                rec[row, 1, i, q] = v[i, q]
                rec[row, 2, i, q] = acc[i, q]
        row += 1
    return row


@jit.jit
def composition_run(state, scheme, steps, system, rec):
    """Symmetric kick-drift splitting steps, compiled.

    Advances ``state = (x, v, acc)`` (arrays (n_nodes, dim), updated in place) over the
    free nodes by ``steps = (dt, n_steps, every, offset, last)`` (the last step is of
    ``last``, landing on the end time), with ``scheme = (kicks, drifts)`` and ``system =
    (free, kdata, f_ext, mass)``: for each drift ``a_i`` with the kick ``b_i`` before it,
    ``v += b_i dt acc``, ``x += a_i dt v``, ``acc = M^-1 (f_ext - f_int(x))``; then
    ``v += b_m dt acc``, with ``f_int`` from :func:`element_force`. The mass is isotropic,
    ``M = M_s (x) I_dim`` over whole free nodes, so ``mass`` is the factor of the scalar
    ``M_s`` and every coordinate is solved at once; ``f_ext`` has shape (n_free_nodes, dim).
    Constrained nodes stay fixed. After step ``s`` (counted from ``offset``), a multiple of
    ``every``, the state is copied into the next row of ``rec (n, 3, n_nodes, dim)``.
    Returns 0, or the step (from 1) at which a state left an element's domain or an element
    reversed (:func:`element_reversed`).
    """
    x = state[0]
    free, mass = system[0], system[3]
    nf, dim = free.size, x.shape[1]
    rhs = np.empty((0 if nf == x.shape[0] else nf, dim))
    return _composition_loop(state, scheme, steps, system, rec,
                             (np.zeros_like(x), rhs, np.empty((mass[2].size, dim)), np.empty_like(x)))


@jit.jit(refcounts=False)
def _composition_loop(state, scheme, steps, system, rec, work):
    """The steps of :func:`composition_run`, in the work arrays ``work = (f, rhs, z,
    x_start)`` (no reference counts: the calls in a stage are a few hundred nanoseconds)."""
    x, v, acc = state
    kicks, drifts = scheme
    free, kdata, f_ext, mass = system
    f, rhs, z, x_start = work
    dt_full, n_steps, every, offset, last = steps
    row = 0
    dim = x.shape[1]
    nf = free.size
    whole = nf == x.shape[0]  # every node free (a free ring): flat loops, solved in place in acc
    xs, vs, accs, fs, fes = x.reshape(x.size), v.reshape(v.size), acc.reshape(acc.size), f.reshape(f.size), f_ext.reshape(f_ext.size)
    x0s = x_start.reshape(x_start.size)
    m = drifts.size
    for s in range(1, n_steps + 1):
        dt = last if s == n_steps else dt_full
        for i in range(xs.size):  # (a slice assignment would allocate: it checks for overlap)
            x0s[i] = xs[i]
        for stage in range(m):
            hb, ha = kicks[stage] * dt, drifts[stage] * dt
            if whole:
                for i in range(xs.size):
                    vs[i] += hb * accs[i]
                    xs[i] += ha * vs[i]
            else:
                for i in range(nf):
                    k = free[i]
                    for q in range(dim):
                        v[k, q] += hb * acc[k, q]
                        x[k, q] += ha * v[k, q]
            fs[:] = 0.0
            if element_force(x, kdata, f) >= 0:
                return s  # a state outside an element's domain: the caller reports the step
            if whole:
                for i in range(xs.size):
                    accs[i] = fes[i] - fs[i]
                cyclic_solve(mass, acc, z)
            else:
                for i in range(nf):
                    for q in range(dim):
                        rhs[i, q] = f_ext[i, q] - f[free[i], q]
                cyclic_solve(mass, rhs, z)
                for i in range(nf):
                    for q in range(dim):
                        acc[free[i], q] = rhs[i, q]
        hb = kicks[m] * dt
        if whole:
            for i in range(xs.size):
                vs[i] += hb * accs[i]
        else:
            for i in range(nf):
                for q in range(dim):
                    v[free[i], q] += hb * acc[free[i], q]
        if element_reversed(x_start, x, kdata) >= 0:
            return s  # an element passed through its domain's edge within the step
        row = _record(rec, row, (offset + s) % every == 0, x, v, acc)
    return 0


@jit.jit
def matvec(mass, x, y):
    """``y = M x`` for the free-dof matrix ``mass = (dense, ab, rows, cols, vals)``: a dense
    ``(n, n)`` array, or else LAPACK general band storage ``ab[u + i - j, j] = M[i, j]``
    plus corner entries (an empty dense array selects the band)."""
    dense, ab, rows, cols, vals = mass
    n = x.size
    if dense.shape[0] == n:
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += dense[i, j] * x[j]
            y[i] = s
        return
    u = (ab.shape[0] - 1) // 2
    y[:] = 0.0
    for j in range(n):
        for k in range(max(-u, -j), min(u, n - 1 - j) + 1):
            y[j + k] += ab[u + k, j] * x[j]
    for e in range(rows.size):
        y[rows[e]] += vals[e] * x[cols[e]]


@jit.jit
def tangent_solve(tangent, b, z):
    """Solve with a factorised step tangent in place: ``tangent = (lu, piv, cyclic)``, a dense
    LU (LAPACK ``getrf``, 0-based pivots) when ``lu`` is square, else the banded Cholesky
    factor with its corner correction ``cyclic`` as in :func:`cyclic_solve`; ``b (n, 1)``."""
    lu, piv, cyclic = tangent
    n = b.shape[0]
    if lu.shape[0] != n:
        cyclic_solve(cyclic, b, z)
        return
    for i in range(n):
        p = piv[i]
        if p != i:
            b[i, 0], b[p, 0] = b[p, 0], b[i, 0]
    for i in range(n):
        s = b[i, 0]
        for j in range(i):
            s -= lu[i, j] * b[j, 0]
        b[i, 0] = s
    for i in range(n - 1, -1, -1):
        s = b[i, 0]
        for j in range(i + 1, n):
            s -= lu[i, j] * b[j, 0]
        b[i, 0] = s / lu[i, i]


@jit.jit
def _step_residual(q, step, system, out, work):
    """The Newmark residual at free positions ``q``: ``w (f_int - f_ext) + c M (q - x_pred) - old``
    (``step = (x_pred, c, w, old)``; ``system = (free, kdata, f_ext, mass)`` as in
    :func:`newmark_run`), evaluated in the work state of ``work = (xw, f, scratch)`` (its
    free entries set to ``q``); the free internal force and the residual go to ``out = (fi,
    r)``. Returns the element outside its domain, or -1."""
    x_pred, c, w, old = step
    free, kdata, f_ext, mass = system
    fi, r = out
    xw, f, work = work
    flat = xw.reshape(-1)
    for i in range(free.size):
        flat[free[i]] = q[i]
    f[:] = 0.0
    bad = element_force(xw, kdata, f)
    if bad >= 0:
        return bad
    ff = f.reshape(-1)
    for i in range(free.size):
        fi[i] = ff[free[i]]
        work[i] = c * (q[i] - x_pred[i])
    matvec(mass, work, r)
    for i in range(free.size):
        r[i] += w * (fi[i] - f_ext[i]) - old[i]
    return -1


#: :func:`_verdict` on a trial of modified Newton: the last iterate stands (the round-off floor),
#: the trial is taken and has converged, it is taken and Newton goes on, or the numpy route
#: must take the step (the kept tangent does not decrease the residual, or contracts too slowly).
STANDS, CONVERGED, GOES_ON, FRESH = 0, 1, 2, 3


@jit.jit(inline=True)
def _kept_tangent_step(tangent, r, q, dq, z, trial):
    """``trial = q - J^-1 r`` with the kept tangent ``J`` (:func:`tangent_solve`); the largest
    entry of the step and ``|r|^2``."""
    for i in range(q.size):
        dq[i, 0] = r[i]
    tangent_solve(tangent, dq, z)
    step_max, l2 = 0.0, 0.0
    for i in range(q.size):
        trial[i] = q[i] - dq[i, 0]
        step_max = max(step_max, abs(dq[i, 0]))
        l2 += r[i] * r[i]
    return step_max, l2


@jit.jit(inline=True)
def _verdict(r_trial, norm, l2, step_max, tol, step_tol, contraction):
    """What modified Newton does with a trial whose residual is ``r_trial``, from an iterate of
    residual ``max|r| = norm`` and ``|r|^2 = l2`` by a step of largest entry ``step_max``, as
    :func:`~.newton.newton` does with a kept factorisation: one of :data:`STANDS`,
    :data:`CONVERGED`, :data:`GOES_ON`, :data:`FRESH`; and the trial's ``max|r|``.
    ``step_tol = xtol (1 + max|x|)``."""
    l2_trial, new_norm = 0.0, 0.0
    for i in range(r_trial.size):
        l2_trial += r_trial[i] * r_trial[i]
        new_norm = max(new_norm, abs(r_trial[i]))
    small = step_max <= step_tol
    floor = norm <= 1e3 * tol
    if floor and not l2_trial < l2:
        return STANDS, new_norm  # the round-off floor
    if not (floor or small) and not l2_trial <= (1.0 - 1e-4) * l2:
        return FRESH, new_norm  # a stale tangent that does not decrease the residual
    if new_norm <= tol or (small and new_norm <= 1e3 * tol):
        return CONVERGED, new_norm
    if new_norm > contraction * norm:
        return FRESH, new_norm  # contracting too slowly: a fresh tangent is needed
    return GOES_ON, new_norm


@jit.jit
def newmark_run(state, scheme, steps, system, tangent, newton, memory, out):
    """Implicit Newmark (and HHT) steps with modified Newton, compiled.

    The compiled twin of :meth:`Newmark.advance` for fixed supports and constant loads:
    ``scheme = (beta, gamma, alpha_hht)``; ``steps = (dt, n_steps, every, offset)`` as in
    :func:`composition_run`, every step of ``dt``; ``system = (free, kdata, f_ext, mass)``:
    the free dofs (indices into ``x.ravel()``), the group's compiled force, and ``f_ext``
    and ``mass`` (see :func:`matvec`) over the free dofs; ``tangent`` (see
    :func:`tangent_solve`) the factorised ``c M + K`` kept from an earlier step of this ``dt``; ``newton = (atol, rtol,
    xtol, max_iter, contraction, mass_norm)`` as :class:`NewtonOptions`, the tolerance
    ``atol + rtol scale`` with the step's force scale of :func:`step_force_scale`.
    ``memory = (f_int, acc_prev)``, free arrays, carry the internal force at the current
    state and the previous acceleration (the predictor's) from step to step. ``out = (rec,
    counts)``: the recorded states, and the counts (iterations, residuals, solves), incremented.

    Returns ``(status, steps_done)``: status 0 when every step converged; 1 when step
    ``steps_done + 1`` needs what only the numpy route does (a fresh tangent, a line search,
    a state outside the domain, an element reversed); the state is then that of step
    ``steps_done``.
    """
    x, v, acc = state
    beta, gamma, alpha_hht = scheme
    dt, n_steps, every, offset = steps
    atol, rtol, xtol, max_iter, contraction, mass_norm = newton
    f_int, acc_prev = memory
    rec, counts = out
    free, kdata, f_ext = system[0], system[1], system[2]
    nf = free.size
    c = 1.0 / (beta * dt * dt)
    w = 1.0 + alpha_hht
    xw, f = x.copy(), np.zeros_like(x)
    fi, fi_trial, q, trial = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    x_pred, v_pred, old, work = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    r, r_trial = np.empty(nf), np.empty(nf)
    dq = np.empty((nf, 1))
    z = np.empty((tangent[2][2].size, 1))
    fe = 0.0
    for i in range(nf):
        fe = max(fe, abs(f_ext[i]))
    xf, vf, af = x.reshape(-1), v.reshape(-1), acc.reshape(-1)
    step, scratch = (x_pred, c, w, old), (xw, f, work)
    row = 0
    for s in range(1, n_steps + 1):
        vmax, fmax, x_size = 0.0, 0.0, 0.0
        for i in range(nf):
            k = free[i]
            x_pred[i], v_pred[i], q[i] = _predict(xf[k], vf[k], af[k], acc_prev[i], dt, beta, gamma)
            old[i] = alpha_hht * (f_int[i] - f_ext[i])
            vmax = max(vmax, abs(vf[k]))
            fmax = max(fmax, abs(f_int[i]))
            x_size = max(x_size, abs(q[i]))
        tol = atol + rtol * max(fmax, fe, mass_norm * vmax / dt, 1e-300)
        if _step_residual(q, step, system, (fi, r), scratch) >= 0:
            return 1, s - 1
        counts[1] += 1
        norm = 0.0
        for i in range(nf):
            norm = max(norm, abs(r[i]))
        it, ok = 0, norm <= tol
        while not ok:
            it += 1
            if it > max_iter or not np.isfinite(norm):
                return 1, s - 1
            step_max, l2 = _kept_tangent_step(tangent, r, q, dq, z, trial)
            counts[2] += 1
            if _step_residual(trial, step, system, (fi_trial, r_trial), scratch) >= 0:
                return 1, s - 1
            counts[1] += 1
            verdict, new_norm = _verdict(r_trial, norm, l2, step_max, tol, xtol * (1.0 + x_size), contraction)
            if verdict == FRESH:
                return 1, s - 1
            if verdict == STANDS:
                break
            _copy(q, trial)
            _copy(r, r_trial)
            _copy(fi, fi_trial)
            if verdict == CONVERGED:
                break
            norm = new_norm
        counts[0] += it
        flat = xw.reshape(-1)
        for i in range(nf):
            flat[free[i]] = q[i]
        if element_reversed(x, xw, kdata) >= 0:
            return 1, s - 1  # the numpy route takes the step, and reports the element
        for i in range(nf):  # the step converged at q, with internal force fi
            k = free[i]
            a1 = c * (q[i] - x_pred[i])
            acc_prev[i] = af[k]
            f_int[i] = fi[i]
            xf[k] = q[i]
            vf[k] = v_pred[i] + gamma * dt * a1
            af[k] = a1
        row = _record(rec, row, (offset + s) % every == 0, x, v, acc)
    return 0, n_steps


@jit.jit
def _loaded_residual(q, step, system, K, out, work):
    """The Newmark residual ``w (f_int - f_ext) + M c (q - x_pred) + coupling - old`` at free
    positions ``q`` with the loads at the end velocity ``v_pred + gamma dt c (q - x_pred)``
    and acceleration ``c (q - x_pred)``: ``step = (t, x_pred, v_pred, c, gdt, w, coupling,
    old)``, with ``t`` the time at the step's end and ``gdt = gamma dt``. ``system`` as in
    :func:`newmark_loaded_run`; ``K`` (empty: none) receives the step matrix (``c M`` plus
    the stiffness share); the free internal and external forces and the residual go to
    ``out = (fi, fe, r)``; ``work = ((xw, vw, aw), scratch, (f_int, f_ext), buffers)``: the
    work state the positions are set into, a free-dof scratch array, the full force arrays
    and the elements' scratch (:func:`~cosserat_strings.framework.core.compiled.step_buffers`).
    Returns the element outside its domain (or -1), and the residual's largest entry and
    squared norm."""
    t, x_pred, v_pred, c, gdt, w, coupling, old = step
    parts, eq, layout, f_const, free, mass = system
    M, cM = mass
    fi, fe, r = out
    (xw, vw, aw), work, (f_int, f_ext), buffers = work
    if K.size:
        _copy(K, cM.reshape(-1))
    xf, vf, af = xw.reshape(-1), vw.reshape(-1), aw.reshape(-1)
    for i in range(free.size):
        k = free[i]
        xf[k] = q[i]
        work[i] = c * (q[i] - x_pred[i])
        vf[k] = v_pred[i] + gdt * work[i]
        af[k] = work[i]
    f_int[:] = 0.0
    _copy(f_ext, f_const)
    bad = -1
    for part in literal_unroll(parts):  # each group with the loads on it (a tuple of mixed types, unrolled)
        if bad < 0:
            bad = add_step_system_into((xw, vw, aw, t), (part[0], part[2]), (part[1], eq, layout),
                                       (w, w * gdt * c, w * c), (f_int, f_ext), K, buffers)
    if bad >= 0:
        return bad, np.inf, np.inf
    matvec(M, work, r)
    norm, l2 = 0.0, 0.0
    for i in range(free.size):
        fi[i] = f_int[free[i]]
        fe[i] = f_ext[free[i]]
        r[i] += w * (fi[i] - fe[i]) + coupling[i] - old[i]
        norm = max(norm, abs(r[i]))
        l2 += r[i] * r[i]
    return -1, norm, l2


#: Why :func:`newmark_loaded_run` handed a step back to the numpy route.
DOMAIN, ITERATIONS, PIVOT, NO_DECREASE, REVERSED = 1, 2, 3, 4, 5


@jit.jit
def newmark_loaded_run(state, scheme, steps, system, prescribed, newton, memory, out):
    """Implicit Newmark (and HHT) steps under loads that depend on the state, the velocity and
    the acceleration (drag, seabed contact, internal damping, added mass) and with moving
    supports, by Newton with :func:`~.newton.newton`'s semantics, compiled.

    The compiled twin of :meth:`Newmark.advance` where every load is either constant or
    offers a compiled record (:func:`~cosserat_strings.framework.core.compiled.load_element`)
    and the free-dof matrices are banded. A fresh step matrix ``c M + w (K - K_ext + gamma dt
    c D_ext + c A_ext)`` is assembled with the residual in one pass
    (:func:`~cosserat_strings.framework.core.compiled.add_step_system`) and factorised without
    pivoting (:func:`~cosserat_strings.framework.core.linalg.band_lu_factor`). With
    ``contraction >= 0`` (``reuse_jacobian``) the factor is kept, from iteration to iteration
    and from step to step, while it contracts the residual by ``contraction`` an iteration;
    the residuals of the trial steps skip the matrix, which is formed (with the residual) at
    the iterate a fresh factor is needed at: formed with every fresh factor's trial instead,
    in case the next iteration needs one there, it was wasted two times in three on the
    mooring line (252 fresh factors, 85 of them right after another; 8 % of its steps' time).
    Full Newton (``contraction < 0``) factorises at every accepted iterate, so there the trials
    form it, unless the last contraction, squared, says the trial converges (the line at dt =
    0.4 s: 555 passes instead of 884 for the same 413 iterations, 19.0 -> 16.6 ms).
    A kept factor whose step does not decrease the residual is replaced by a fresh one at
    once; a fresh one backtracks (Armijo on ``|r|^2``). A step whose Newton with kept factors ends
    without convergence is taken once more from its predictor by full Newton (a fresh factor
    every iteration), before it is handed back.

    ``system = (parts, eq, layout, f_const, free, mass)``: per group ``(record, connectivity,
    loads)`` (a string group's compiled force, or ``NoForce`` for a point group; each group
    its own kinds of loads: the parts are unrolled), the dof numbering, the band layout, the
    constant loads' force (n_dofs,), the free dofs, and ``mass = (M, cM)``: the free-dof mass
    in :func:`matvec`'s form and ``c M`` in general band storage. ``prescribed = (fixed, xp,
    vp, ap, M_fp)``: the constrained dofs, their values at the end of each step, (n_steps,
    n_fixed), and the mass coupling ``M_fp`` (n_free, n_fixed) of their accelerations to the
    free dofs.
    ``newton = (atol, rtol, xtol, max_iter, max_backtracks, armijo, mass_norm, contraction)``
    (``contraction < 0``: a fresh factor every iteration); ``memory = (f_int, f_ext,
    acc_prev, lu, kept)``: free arrays carried from step to step, and the factor ``lu`` (the
    shape of ``cM``), valid where ``kept[0]`` is 1 (both carried from call to call).
    ``out = (rec, counts)``, the counts (iterations, residuals, solves, backtracks,
    factorisations) incremented. Other arguments as in :func:`newmark_run`, with the same
    return: ``(status, steps_done)``; status nonzero when step ``steps_done + 1`` needs the numpy route, and
    why: :data:`DOMAIN` (a state outside an element's domain), :data:`ITERATIONS` (too
    many, or a residual not finite), :data:`PIVOT` (a pivot too small), :data:`NO_DECREASE`
    (no decrease of the residual along a fresh Newton direction within the backtracks),
    :data:`REVERSED` (an element reversed).
    """
    x, v, acc = state
    beta, gamma, alpha_hht = scheme
    dt, n_steps, every, offset = steps
    atol, rtol, xtol, max_iter, max_back, armijo, mass_norm, contraction = newton
    f_int, f_ext, acc_prev, lu, kept = memory
    fixed, xp, vp, ap, M_fp = prescribed
    rec, counts = out
    cM = system[5][1]
    free = system[4]
    u = system[2][2]
    nf, nc = free.size, fixed.size
    c = 1.0 / (beta * dt * dt)
    w = 1.0 + alpha_hht
    gdt = gamma * dt
    xw, vw, aw = x.copy(), v.copy(), acc.copy()
    fi, fe, fi_t, fe_t = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    q, q0, trial, x_pred, v_pred = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    old, coupling, work, r, r_t = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    K, no_matrix, dq = np.empty(cM.size), np.empty(0), np.empty(nf)
    Kb = K.reshape(cM.shape)
    xf, vf, af = x.reshape(-1), v.reshape(-1), acc.reshape(-1)
    xwf, vwf, awf = xw.reshape(-1), vw.reshape(-1), aw.reshape(-1)
    n_nodes = 1
    for part in literal_unroll(system[0]):
        n_nodes = max(n_nodes, part[1].shape[1])
    scratch = ((xw, vw, aw), work, (np.empty(xwf.size), np.empty(xwf.size)), step_buffers(n_nodes, x.shape[1]))
    row = 0
    first = last = 1.0  # the residual's contraction in the last step's first iteration, and in the last one
    for s in range(1, n_steps + 1):
        vmax, fmax, x_size = 0.0, 0.0, 0.0
        for j in range(nc):
            xwf[fixed[j]] = xp[s - 1, j]
            vwf[fixed[j]] = vp[s - 1, j]
            awf[fixed[j]] = ap[s - 1, j]
        for i in range(nf):
            k = free[i]
            x_pred[i], v_pred[i], q[i] = _predict(xf[k], vf[k], af[k], acc_prev[i], dt, beta, gamma)
            old[i] = alpha_hht * (f_int[i] - f_ext[i])
            cp = 0.0
            for j in range(nc):
                cp += M_fp[i, j] * ap[s - 1, j]
            coupling[i] = cp
            vmax = max(vmax, abs(vf[k]))
            fmax = max(fmax, abs(f_int[i]), abs(f_ext[i]))
            x_size = max(x_size, abs(q[i]))
        tol = atol + rtol * max(fmax, mass_norm * vmax / dt, 1e-300)
        t = (offset + s) * dt  # the step's end
        step = (t, x_pred, v_pred, c, gdt, w, coupling, old)
        _copy(q0, q)
        for attempt in range(2):  # where kept factors fail, the step once more by full Newton
            contract = contraction if attempt == 0 else -1.0
            if attempt == 1:
                _copy(q, q0)
            if contract < 0.0:
                kept[0] = 0  # no factor carried from the last step either, as newton without reuse
            matrix_at_q = kept[0] == 0  # the step matrix is assembled where it will be factorised
            bad, norm, l2 = _loaded_residual(q, step, system, K if matrix_at_q else no_matrix, (fi, fe, r),
                                             scratch)
            if bad >= 0:
                return DOMAIN, s - 1
            counts[1] += 1
            it, status = 0, np.int64(0)  # (int64: literals of two values do not unify)
            while norm > tol:
                it += 1
                if it > max_iter or not np.isfinite(norm):
                    status = np.int64(ITERATIONS)
                    break
                fresh = kept[0] == 0
                if fresh:
                    if not matrix_at_q:
                        bad, norm, l2 = _loaded_residual(q, step, system, K, (fi, fe, r), scratch)
                        if bad >= 0:
                            return DOMAIN, s - 1
                        counts[1] += 1
                    if band_lu_factor(Kb, u, lu, 1e-12) >= 0:
                        return PIVOT, s - 1
                    kept[0] = 1
                    counts[4] += 1
                _copy(dq, r)
                band_lu_solve(lu, u, dq)
                counts[2] += 1
                step_max = 0.0
                for i in range(nf):
                    step_max = max(step_max, abs(dq[i]))
                small = step_max <= xtol * (1.0 + x_size)
                floor = norm <= 1e3 * tol
                lam, back, accepted = 1.0, 0, False
                # full Newton factorises at every iterate: its trials form the step matrix too,
                # unless the last contraction (quadratic) says this one converges. (Kept factors
                # need a fresh one after a trial as often as not, unforeseeably: there a trial
                # with the matrix was a wasted half of a pass as often as it saved one.)
                ratio = last if it > 1 else first
                with_matrix = contract < 0.0 and norm * ratio * ratio > tol
                matrix_at_q = False
                while True:  # a backtracking line search on |r|^2 (Armijo), as newton's
                    for i in range(nf):
                        trial[i] = q[i] - lam * dq[i]
                    bad, new_norm, l2_t = _loaded_residual(trial, step, system, K if with_matrix else no_matrix,
                                                           (fi_t, fe_t, r_t), scratch)
                    if bad >= 0:
                        return DOMAIN, s - 1
                    counts[1] += 1
                    if floor or small or l2_t <= (1.0 - armijo * lam) ** 2 * l2:
                        accepted = True
                        break
                    if not fresh:
                        break  # a kept factor that does not decrease the residual: a fresh one at q
                    back += 1
                    if back > max_back:
                        status = np.int64(NO_DECREASE)  # no decrease along the Newton direction
                        break
                    lam *= 0.5
                counts[3] += min(back, max_back)
                if status:
                    break
                if not accepted:
                    kept[0] = 0
                    continue
                if floor and not l2_t < l2:
                    break  # the round-off floor: q stands
                _copy(q, trial)
                _copy(r, r_t)
                _copy(fi, fi_t)
                _copy(fe, fe_t)
                matrix_at_q = with_matrix
                last = new_norm / norm
                if it == 1:
                    first = last
                if new_norm > contract * norm and new_norm > tol:
                    kept[0] = 0  # contracting too slowly (or no factor kept): a fresh one next
                norm, l2 = new_norm, l2_t
                if small and norm <= 1e3 * tol:
                    break
            counts[0] += it
            if status == 0:
                break
            if contract < 0.0:
                return status, s - 1  # full Newton failed too: the numpy route takes the step
        for i in range(nf):
            xwf[free[i]] = q[i]
        flipped = False
        for part in literal_unroll(system[0]):
            flipped = flipped or element_reversed(x, xw, part[0]) >= 0
        if flipped:
            return REVERSED, s - 1  # the numpy route takes the step, and reports the element
        for i in range(nf):  # the step converged at q
            k = free[i]
            a1 = c * (q[i] - x_pred[i])
            acc_prev[i] = af[k]
            f_int[i] = fi[i]
            f_ext[i] = fe[i]
            xf[k] = q[i]
            vf[k] = v_pred[i] + gdt * a1
            af[k] = a1
        for j in range(nc):
            xf[fixed[j]] = xp[s - 1, j]
            vf[fixed[j]] = vp[s - 1, j]
            af[fixed[j]] = ap[s - 1, j]
        row = _record(rec, row, (offset + s) % every == 0, x, v, acc)
    return 0, n_steps


@jit.jit
def _midpoint_residual(q, step, system, r, work):
    """The energy-momentum residual ``M (v1 - v0) / dt + f_alg(x0, x1) - f_ext`` into ``r`` at
    free positions ``q`` (``v1 = 2 (q - q0) / dt - v0``; ``step = (x0, q0, v0, dt)``, ``system
    = (free, kdata, f_ext, mass)``), in the work state of ``work = (xw, f, scratch)``; the
    element whose director vanished, or -1."""
    x0, q0, v0, dt = step
    free, kdata, f_ext, mass = system
    xw, f, work = work
    flat = xw.reshape(-1)
    for i in range(free.size):
        flat[free[i]] = q[i]
    f[:] = 0.0
    bad = element_algorithmic_force(x0, xw, kdata, f)
    if bad >= 0:
        return bad
    c = 2.0 / (dt * dt)
    for i in range(free.size):
        work[i] = c * (q[i] - q0[i] - dt * v0[i])
    matvec(mass, work, r)
    ff = f.reshape(-1)
    for i in range(free.size):
        r[i] += ff[free[i]] - f_ext[i]
    return -1


@jit.jit
def energy_momentum_run(state, steps, system, factors, newton, f_int, out):
    """Energy-momentum steps (:class:`~.energy_momentum.EnergyMomentum`) with modified Newton,
    compiled: the twin of its numpy step for fixed supports and constant loads. The residual
    is :func:`_midpoint_residual`, with the group's discrete gradient
    (:func:`~cosserat_strings.framework.core.compiled.element_algorithmic_force`); ``factors =
    (tangent, mass_lu)``: a factorised step tangent kept from an earlier step of this ``dt``
    and the factorised mass, each in :func:`tangent_solve`'s form (the mass gives each
    recorded state, and the last, its consistent acceleration ``M^-1 (f_ext - f_int)``, as
    the numpy step gives every state; Newton starts from the mean accelerations of the last
    two steps, extrapolated).
    ``newton = (atol, rtol, xtol, max_iter, contraction, mass_norm)``; the tolerance is that
    of the numpy step: ``atol`` raised to the inertia term's round-off ``eps (2 / dt^2) |M|
    |q0|``, plus ``rtol`` times :func:`~.implicit.step_force_scale` of the step's start.
    ``f_int`` (free) carries the internal force at the last state given its acceleration (the
    force scale of the steps that follow).
    ``state``, ``steps``, ``system``, ``out`` and the return as in :func:`newmark_run`."""
    x, v, acc = state
    dt, n_steps, every, offset = steps
    atol0, rtol, xtol, max_iter, contraction, mass_norm = newton
    tangent, mass_lu = factors
    rec, counts = out
    free, kdata, f_ext = system[0], system[1], system[2]
    nf = free.size
    c = 2.0 / (dt * dt)
    eps = np.finfo(np.float64).eps
    x0, xw, f = x.copy(), x.copy(), np.zeros_like(x)
    q, q0, v0, trial = np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf)
    r, r_trial, work = np.empty(nf), np.empty(nf), np.empty(nf)
    dq = np.empty((nf, 1))
    z = np.empty((tangent[2][2].size, 1))
    zm = np.empty((mass_lu[2][2].size, 1))
    xf, vf, af = x.reshape(-1), v.reshape(-1), acc.reshape(-1)
    x0f = x0.reshape(-1)
    a_mid, a_last = np.empty(nf), np.empty(nf)  # the last two steps' mean accelerations (v1 - v0) / dt
    for i in range(nf):
        a_mid[i] = a_last[i] = af[free[i]]
    step, scratch = (x0, q0, v0, dt), (xw, f, work)
    row = 0
    for s in range(1, n_steps + 1):
        fmax, vmax, q0max, x_size = 0.0, 0.0, 0.0, 0.0
        for k in range(xf.size):
            x0f[k] = xf[k]
        for i in range(nf):
            k = free[i]
            q0[i], v0[i] = xf[k], vf[k]
            # Newton's start: the mean acceleration extrapolated from the last two steps (the
            # start only: the answer is the same)
            q[i] = q0[i] + dt * v0[i] + 0.5 * dt * dt * (2.0 * a_mid[i] - a_last[i])
            fmax = max(fmax, abs(f_int[i]))
            vmax = max(vmax, abs(v0[i]))
            q0max = max(q0max, abs(q0[i]))
            x_size = max(x_size, abs(q[i]))
        tol = max(atol0, eps * c * mass_norm * max(q0max, 1e-300)) + rtol * max(fmax, mass_norm * vmax / dt, 1e-300)
        if _midpoint_residual(q, step, system, r, scratch) >= 0:
            return 1, s - 1
        counts[1] += 1
        norm = 0.0
        for i in range(nf):
            norm = max(norm, abs(r[i]))
        it, ok = 0, norm <= tol
        while not ok:
            it += 1
            if it > max_iter or not np.isfinite(norm):
                return 1, s - 1
            step_max, l2 = _kept_tangent_step(tangent, r, q, dq, z, trial)
            counts[2] += 1
            if _midpoint_residual(trial, step, system, r_trial, scratch) >= 0:
                return 1, s - 1
            counts[1] += 1
            verdict, new_norm = _verdict(r_trial, norm, l2, step_max, tol, xtol * (1.0 + x_size), contraction)
            if verdict == FRESH:
                return 1, s - 1
            if verdict == STANDS:
                break
            _copy(q, trial)
            _copy(r, r_trial)
            if verdict == CONVERGED:
                break
            norm = new_norm
        counts[0] += it
        flat = xw.reshape(-1)
        for i in range(nf):
            flat[free[i]] = q[i]
        if element_reversed(x0, xw, kdata) >= 0:
            return 1, s - 1  # the numpy route takes the step, and reports the element
        due = (offset + s) % every == 0 or s == n_steps
        if due:  # the consistent acceleration of the new state, where it is recorded or handed back
            f[:] = 0.0
            if element_force(xw, kdata, f) >= 0:
                return 1, s - 1
            ff = f.reshape(-1)
            for i in range(nf):
                f_int[i] = ff[free[i]]
                dq[i, 0] = f_ext[i] - f_int[i]
            tangent_solve(mass_lu, dq, zm)
            counts[1] += 1
            counts[2] += 1
        for i in range(nf):  # the step converged at q
            k = free[i]
            xf[k] = q[i]
            vf[k] = 2.0 * (q[i] - q0[i]) / dt - v0[i]
            a_last[i] = a_mid[i]
            a_mid[i] = (vf[k] - v0[i]) / dt
            if due:
                af[k] = dq[i, 0]
        row = _record(rec, row, (offset + s) % every == 0, x, v, acc)
    return 0, n_steps
