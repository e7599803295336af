"""The seam through which element groups plug compiled kernels into compiled framework code.

An element group that offers a compiled route returns a data record of its own type from
:meth:`ElementGroup.compiled_force` and registers, for that type, an implementation of
:func:`element_force` with ``numba.extending.overload``. The framework's compiled
functions are module-level (numba caches them across processes) and call the stub.
"""
from __future__ import annotations

import collections

import numpy as np

from . import jit

#: The compiled record of a group without internal force (point masses) that compiled steps
#: visit for the loads on it: its force and tangent are zero, and nothing in it can reverse.
NoForce = collections.namedtuple("NoForce", ["n_elems"])


def element_force(x, data, out):
    """Add the internal force of the element group described by ``data`` into ``out``; return
    the first element whose state is outside its domain (it is left unevaluated), else -1.

    A stub for compiled code: an element group that offers a compiled route returns a
    ``data`` record of its own type from :meth:`ElementGroup.compiled_force` and registers
    the implementation for that type with ``numba.extending.overload(element_force)``.
    Compiled loops are module-level functions, so numba caches them across processes.
    """
    raise NotImplementedError("no compiled force is registered for this element data")


def element_algorithmic_force(x0, x1, data, out):
    """Add the discrete gradient of the strain energy between states ``x0`` and ``x1`` of the
    element group described by ``data`` into ``out (n_nodes, dim)``
    (:meth:`ElementGroup.algorithmic_force`, the energy-momentum step's internal force); return
    the first element whose director vanished in either state, else -1.

    A stub for compiled code, like :func:`element_force`, registered for the same data type.
    """
    raise NotImplementedError("no compiled algorithmic force is registered for this element data")


def element_matrix(x, data, e, fe, Ke):
    """Write element ``e``'s internal force ``fe (n_nodes_e, dim)`` and tangent
    ``Ke (n_nodes_e dim, n_nodes_e dim)`` (the layout of :meth:`ElementGroup.force_and_stiffness`);
    return False where its state is outside the element's domain.

    A stub for compiled code, like :func:`element_force`: a group whose compiled data record
    has an :func:`element_force` implementation registers this one for the same type.
    """
    raise NotImplementedError("no compiled element matrix is registered for this element data")


def element_reversed(x0, x1, data):
    """The first element of the group described by ``data`` whose configuration reversed
    between states ``x0`` and ``x1`` (it must have passed outside its domain on the way), or -1.

    A stub for compiled code, like :func:`element_force`, registered for the same data type
    (:meth:`ElementGroup.reversed_element` is the reference).
    """
    raise NotImplementedError("no compiled reversal check is registered for this element data")


@jit.jit(inline=True)
def component(a, i, q, dim):
    """``a[i, q]``, or 0 for the coordinates a planar model lacks: kernels hold small vectors as
    3-tuples of scalars, which stay in registers (small arrays indexed in loops were measured
    several times slower)."""
    return a[i, q] if q < dim else 0.0


@jit.jit
def add_element_force(x, data, out):
    """``out += f_int`` of the group described by ``data`` (nodal arrays (n_nodes, dim)); the
    first element outside its domain, or -1."""
    return element_force(x, data, out)


@jit.jit(inline=True)
def _entry(kind, n, u, keys, band, r, c):
    """The place of free-dof entry ``(r, c)`` in flat matrix data (see :func:`add_element_tangent`)."""
    if kind == 0:
        return r * n + c
    if kind == 2 and abs(r - c) > n // 2:
        return band + np.searchsorted(keys, r * n + c)
    return (u + r - c) * n + c


#: Element matrices up to this size are scattered by loops of a constant trip count (two-node
#: elements in 3-D): unrolled, measured 7 % faster on the 10^6-point chain.
SMALL_ELEMENT = 6


@jit.jit(inline=True)
def _scatter(layout, band, free, Ke, K):
    """Add the element matrix ``Ke`` into the flat matrix data ``K`` at the free dofs ``free``
    of its rows and columns (-1: constrained, skipped)."""
    nd = free.size
    if nd <= SMALL_ELEMENT and (layout[0] == 1 or layout[0] == 3) and _contiguous(free):
        _scatter_band_block(layout, free[0], Ke, K, SMALL_ELEMENT)
    elif nd <= SMALL_ELEMENT:
        _scatter_entries(layout, band, free, Ke, K, SMALL_ELEMENT)
    else:
        _scatter_entries(layout, band, free, Ke, K, nd)


@jit.jit(inline=True)
def _contiguous(free):
    """Whether the element's dofs are all free and numbered ``free[0], free[0] + 1, ...`` (an
    element of a chain numbered along it): its matrix is then one block of the band."""
    ok = free[0] >= 0
    for i in range(1, free.size):
        ok = ok and free[i] == free[0] + i
    return ok


@jit.jit(inline=True)
def _scatter_band_block(layout, first, Ke, K, bound):
    """:func:`_scatter` of an element whose dofs are ``first + i`` (:func:`_contiguous`) into band
    storage, ``K[(u + i - j) n + first + j] += Ke[i, j]``: no index lookups and no branches per
    entry, the lower triangle alone for a symmetric tangent's lower half (kind 3). Measured on
    the spinning string's tangent pass (5e4 elements): 7.8 -> 4.2 ms, the element's own
    arithmetic included; ``bound >= Ke.shape[0]``, a constant, lets the loops unroll."""
    kind, n, u = layout[0], layout[1], layout[2]
    nd = Ke.shape[0]
    for i in range(bound):
        if i >= nd:
            break
        for j in range(bound):
            if j >= nd or (kind == 3 and j > i):
                break
            K[(u + i - j) * n + first + j] += Ke[i, j]


@jit.jit(inline=True)
def _scatter_entries(layout, band, free, Ke, K, bound):
    """The loops of :func:`_scatter`; ``bound >= free.size`` caps them (a compile-time constant
    lets them be unrolled)."""
    kind, n, u, keys = layout
    nd = free.size
    for i in range(bound):
        if i >= nd:
            break
        r = free[i]
        if r < 0:
            continue
        for j in range(bound):
            if j >= nd:
                break
            c = free[j]
            if c >= 0 and (kind != 3 or r >= c):
                K[_entry(kind, n, u, keys, band, r, c)] += Ke[i, j]


@jit.jit
def add_element_tangent(x, data, conn, eq, layout, f, K, scale):
    """Assemble, in one pass, the group's internal force into ``f (n_dofs,)`` and its free-dof
    tangent into the flat matrix data ``K`` of the assembler's storage; ``scale[0]`` is raised
    to the largest element force entry. No element matrix is stored: each is scattered as
    it is formed (:meth:`Assembler.matrix` is the reference).

    ``layout = (kind, n, u, corner_keys)``: ``kind`` 0 dense (``K[r n + c]``), 1 banded
    (``K[(u + r - c) n + c]``), 2 band plus corners (the entries with ``|r - c| > n // 2``
    after the band, in the order of the sorted keys ``r n + c``), 3 banded, the entries
    with ``r >= c`` alone (a symmetric tangent's lower half). ``eq`` numbers the free
    dofs (-1 for constrained ones). Returns the first element outside its domain, or -1.
    """
    nd = conn.shape[1] * x.shape[1]
    return _tangent_pass(x, data, (conn, eq, layout), (f, K, scale),
                         (np.empty((conn.shape[1], x.shape[1])), np.empty((nd, nd)), np.empty(nd, dtype=np.int64),
                          np.empty(nd, dtype=np.int64)))


@jit.jit(refcounts=False)
def _tangent_pass(x, data, numbering, out, work):
    """The element loop of :func:`add_element_tangent` (``numbering = (conn, eq, layout)``,
    ``out = (f, K, scale)``), in the work arrays ``work = (fe, Ke, dofs, free)`` (no
    reference counts: the element's kernel is inlined here)."""
    conn, eq, layout = numbering
    f, K, scale = out
    fe, Ke, dofs, free = work
    kind, n, u, keys = layout
    n_e, n_n = conn.shape
    dim = x.shape[1]
    band = (2 * u + 1) * n
    top = scale[0]
    for e in range(n_e):
        if not element_matrix(x, data, e, fe, Ke):
            scale[0] = top
            return e
        for a in range(n_n):
            for p in range(dim):
                i = a * dim + p
                dofs[i] = conn[e, a] * dim + p
                free[i] = eq[dofs[i]]
                f[dofs[i]] += fe[a, p]
                top = max(top, abs(fe[a, p]))
        _scatter(layout, band, free, Ke, K)
    scale[0] = top
    return -1


def load_element(state, data, e, fe, Ke, coef, work):
    """Add the load described by ``data`` on element ``e`` of the group it was compiled for:
    its nodal forces into ``fe (n_nodes_e, dim)`` and, where one of ``coef = (kx, kv, ka)`` is
    nonzero, ``-kx d f / d x + kv (-d f / d v) + ka (-d f / d a)`` into ``Ke (n_nodes_e dim,
    n_nodes_e dim)`` (the load's share of an implicit step's matrix) in the state ``state =
    (x, v, a, t)``: positions, velocities and accelerations (n_nodes, dim) at the time ``t``.
    ``work (8, dim, dim)`` is scratch space the kernel may overwrite (an allocation per
    element would cost more than the arithmetic).

    A stub for compiled code, like :func:`element_force`: a load that offers a compiled
    route returns a record of its own type from :meth:`Load.compiled` and registers the
    implementation for that type with ``numba.extending.overload(load_element)``. Its
    :meth:`Load.element_forces`, :meth:`Load.element_tangents` and :meth:`Load.element_damping`
    are the reference.
    """
    raise NotImplementedError("no compiled load is registered for this load data")


def record_class(data):
    """The namedtuple class of a compiled record's numba type (None for other types): what an
    overload of :func:`load_element` (or :func:`element_force`) dispatches on."""
    from numba import types

    return data.instance_class if isinstance(data, types.BaseNamedTuple) else None


try:  # pragma: no cover - depends on the platform
    from numba import literal_unroll
except ImportError:  # pragma: no cover
    def literal_unroll(items):
        return items


@jit.jit
def add_step_system(state, data, loads, numbering, coef, forces, K):
    """One pass over the elements of the group ``data`` and the loads on them in the state
    ``state = (x, v, a, t)`` (positions, velocities, accelerations, time): the internal force
    into ``f_int (n_dofs,)``, the loads' force into ``f_ext (n_dofs,)`` (``forces = (f_int,
    f_ext)``) and, where ``K`` is not empty, an implicit step's stiffness share ``w (K_int -
    d f_ext / d x) + kv (-d f_ext / d v) + ka (-d f_ext / d a)`` into the flat free-dof matrix
    data ``K`` (``coef = (w, kv, ka)``; ``numbering = (conn, eq, layout)``: the group's
    connectivity, the dof numbering, and ``layout`` as in :func:`add_element_tangent`).

    ``loads`` is a tuple of compiled load records on the group's elements (see
    :func:`load_element`). Returns the first element outside its domain, or -1. Its scratch
    is allocated here; a caller that makes many passes gives its own to
    :func:`add_step_system_into`.
    """
    return add_step_system_into(state, (data, loads), numbering, coef, forces, K,
                                step_buffers(numbering[0].shape[1], state[0].shape[1]))


@jit.jit(inline=True)
def step_buffers(n_nodes, dim):
    """Scratch for :func:`add_step_system_into` on elements of up to ``n_nodes`` nodes in ``dim``
    dimensions: flat arrays the pass views at each group's sizes."""
    nd = n_nodes * dim
    return (np.empty(nd), np.empty(nd), np.empty(nd * nd), np.empty(8 * dim * dim), np.empty(nd, dtype=np.int64),
            np.empty(nd, dtype=np.int64))


@jit.jit
def add_step_system_into(state, group, numbering, coef, forces, K, buffers):
    """:func:`add_step_system` on ``group = (data, loads)`` in the scratch ``buffers``
    (:func:`step_buffers`, for elements with at least as many nodes): a pass that allocates
    nothing (measured: the six arrays cost about 0.5 us a pass of a 40-element line)."""
    data, loads = group
    x = state[0]
    conn = numbering[0]
    n_n, dim = conn.shape[1], x.shape[1]
    nd = n_n * dim
    if K.size == 0:
        bad = element_force(x, data, forces[0].reshape(x.shape))
        if bad >= 0:
            return bad
    fe, fl, Ke, work, dofs, free = buffers
    views = (fe[:nd].reshape((n_n, dim)), fl[:nd].reshape((n_n, dim)), Ke[:nd * nd].reshape((nd, nd)),
             work[:8 * dim * dim].reshape((8, dim, dim)), dofs[:nd], free[:nd])
    return _step_system_pass(state, data, loads, numbering, coef, forces, K, views)


@jit.jit(refcounts=False)
def _step_system_pass(state, data, loads, numbering, coef, forces, K, work_arrays):
    """The element loop of :func:`add_step_system`, in the work arrays ``(fe, fl, Ke, work,
    dofs, free)`` (no reference counts: the kernels are inlined here)."""
    x = state[0]
    conn, eq, layout = numbering
    f_int, f_ext = forces
    fe, fl, Ke, work, dofs, free = work_arrays
    kind, n, u, keys = layout
    w, kv, ka = coef
    n_e, n_n = conn.shape
    dim = x.shape[1]
    nd = n_n * dim
    want = K.size > 0
    band = (2 * u + 1) * n
    for e in range(n_e):
        if want:
            if not element_matrix(x, data, e, fe, Ke):
                return e
            for i in range(nd):
                for j in range(nd):
                    Ke[i, j] *= w
        fl[:] = 0.0
        for ld in literal_unroll(loads):  # a tuple of mixed record types, unrolled when compiled
            load_element(state, ld, e, fl, Ke, (w, kv, ka) if want else (0.0, 0.0, 0.0), work)
        for end in range(n_n):
            for p in range(dim):
                i = end * dim + p
                dofs[i] = conn[e, end] * dim + p
                if want:  # the free numbering, for the matrix alone (measured 7 % of a force pass)
                    free[i] = eq[dofs[i]]
                    f_int[dofs[i]] += fe[end, p]
                f_ext[dofs[i]] += fl[end, p]
        if want:
            _scatter(layout, band, free, Ke, K)
    return -1


if jit.available():
    from numba.extending import overload

    def _is_no_force(data):
        return record_class(data) is NoForce

    @overload(element_force)
    def _no_force(x, data, out):
        return (lambda x, data, out: -1) if _is_no_force(data) else None

    @overload(element_reversed)
    def _no_force_reversed(x0, x1, data):
        return (lambda x0, x1, data: -1) if _is_no_force(data) else None

    @overload(element_matrix, inline="always")
    def _no_force_matrix(x, data, e, fe, Ke):
        if not _is_no_force(data):
            return None

        def impl(x, data, e, fe, Ke):
            fe[:] = 0.0
            Ke[:] = 0.0
            return True
        return impl
