"""The compiled band kernels: banded Cholesky and LU, their solves, the dense cyclic factor."""
from __future__ import annotations

import numpy as np

from .. import jit

#: The machine epsilon: a pivot below ``64 EPS`` times the largest is taken as zero.
EPS = np.finfo(float).eps


#: Half-bandwidths up to this run the band kernels' inner loops with a constant trip count
#: (which lets them be unrolled).
NARROW = 8


@jit.jit
def band_cholesky_solve(cb, inv, b):
    """Solve ``L L^T y = b`` in place for every column of ``b (n, m)``, ``L`` in LAPACK lower
    band storage (``dpbtrf``): ``L[j + k, j] = cb[k, j]``; ``inv = 1 / cb[0]``."""
    u, n = cb.shape[0] - 1, cb.shape[1]
    m = b.shape[1]
    if u == 1 and m == 3:  # the scalar mass of two-node elements, solved for x, y, z at once
        _tridiagonal_solve3(cb, inv, b)
        return
    if u == 1:  # tridiagonal: no inner loop
        for q in range(m):
            b[0, q] *= inv[0]
        for j in range(1, n):
            c, d = cb[1, j - 1], inv[j]
            for q in range(m):
                b[j, q] = (b[j, q] - c * b[j - 1, q]) * d
        for q in range(m):
            b[n - 1, q] *= inv[n - 1]
        for j in range(n - 2, -1, -1):
            c, d = cb[1, j], inv[j]
            for q in range(m):
                b[j, q] = (b[j, q] - c * b[j + 1, q]) * d
        return
    for j in range(n):
        for q in range(m):  # a local sum: no store-to-load chain through b
            s = b[j, q]
            for k in range(1, min(u, j) + 1):
                s -= cb[k, j - k] * b[j - k, q]
            b[j, q] = s * inv[j]
    band_cholesky_back(cb, inv, b)


@jit.jit
def band_cholesky_back(cb, inv, b):
    """The second half of :func:`band_cholesky_solve`: ``L^T y = b`` in place."""
    u, n = cb.shape[0] - 1, cb.shape[1]
    m = b.shape[1]
    for j in range(n - 1, -1, -1):
        for q in range(m):
            s = b[j, q]
            for k in range(1, min(u, n - 1 - j) + 1):
                s -= cb[k, j] * b[j + k, q]
            b[j, q] = s * inv[j]


@jit.jit(inline=True)
def _tridiagonal_solve3(cb, inv, b):
    """The tridiagonal case of :func:`band_cholesky_solve` for three columns: the last row
    solved is held in registers, not loaded back from ``b`` (measured 1.5x faster)."""
    n = cb.shape[1]
    d = inv[0]
    p0, p1, p2 = b[0, 0] * d, b[0, 1] * d, b[0, 2] * d
    b[0, 0], b[0, 1], b[0, 2] = p0, p1, p2
    for j in range(1, n):
        c, d = cb[1, j - 1], inv[j]
        p0, p1, p2 = (b[j, 0] - c * p0) * d, (b[j, 1] - c * p1) * d, (b[j, 2] - c * p2) * d
        b[j, 0], b[j, 1], b[j, 2] = p0, p1, p2
    d = inv[n - 1]
    p0, p1, p2 = p0 * d, p1 * d, p2 * d
    b[n - 1, 0], b[n - 1, 1], b[n - 1, 2] = p0, p1, p2
    for j in range(n - 2, -1, -1):
        c, d = cb[1, j], inv[j]
        p0, p1, p2 = (b[j, 0] - c * p0) * d, (b[j, 1] - c * p1) * d, (b[j, 2] - c * p2) * d
        b[j, 0], b[j, 1], b[j, 2] = p0, p1, p2


@jit.jit
def band_cholesky_solve_decaying(cb, inv, b, spans):
    """:func:`band_cholesky_solve` for right-hand sides nonzero in a few rows whose solutions
    decay away from them (the corner columns of a ring): values below ``1e-18`` of the
    column's largest so far are set to zero (they change a solution that uses them by less
    than its round-off, and subnormal numbers would be a hundred times slower), and each
    substitution stops once ``u`` rows in a row are zero past the right-hand side, so the
    cost is the length of the decay, not ``n``. On entry ``spans[q] = (first, last + 1)``
    holds the rows where column ``q`` of ``b`` may be nonzero (``(0, n)`` when unknown); on
    return, the rows where column ``q`` of the solution is nonzero."""
    n = cb.shape[1]
    for q in range(b.shape[1]):
        lo, hi = n, -1
        for j in range(max(spans[q, 0], 0), min(spans[q, 1], n)):
            if b[j, q] != 0.0:
                lo, hi = min(lo, j), j
        if hi < 0:
            spans[q, 0] = spans[q, 1] = 0
            continue
        last = _decaying_pass(cb, inv, b, q, lo, 1, hi)  # forward: L z = b, from the first nonzero
        first = _decaying_pass(cb, inv, b, q, last, -1, lo)  # backward: L^T y = z, from the last
        spans[q, 0], spans[q, 1] = first, last + 1


@jit.jit(inline=True)
def _decaying_pass(cb, inv, b, q, start, step, edge):
    """One substitution of :func:`band_cholesky_solve_decaying` on column ``q``, from row ``start``
    in direction ``step`` (1: forward with ``L``, -1: backward with ``L^T``), until ``u`` rows in
    a row are zero beyond row ``edge``; returns the farthest nonzero row."""
    u, n = cb.shape[0] - 1, cb.shape[1]
    zeros, far, big = 0, start, 0.0
    j = start
    while 0 <= j < n:
        s = b[j, q]
        for k in range(1, min(u, abs(j - start)) + 1):
            i = j - step * k  # a row done earlier in this pass; L[max(i, j), min(i, j)]
            s -= cb[k, min(i, j)] * b[i, q]
        s *= inv[j]
        big = max(big, abs(s))
        if abs(s) <= 1e-18 * big:
            s = 0.0
        b[j, q] = s
        zeros = zeros + 1 if s == 0.0 else 0
        if s != 0.0:
            far = j
        if (j - edge) * step > 0 and zeros >= u:
            break
        j += step
    return far


@jit.jit
def band_cholesky_factor(ab, u, cb, inv, b):
    """``A = L L^T`` for a symmetric band matrix in LAPACK general band storage ``ab``
    (``ab[u + i - j, j] = A[i, j]``; only the lower rows ``ab[u:]`` are read, ``ab`` is left
    as it is). Writes ``L`` in LAPACK lower band storage into ``cb (u + 1, n)``
    (``cb[k, j] = L[j + k, j]``, the layout of ``dpbtrf``) and ``inv = 1 / cb[0]``; returns
    -1 or the first column whose pivot is not positive, and the smallest and largest pivot
    ``L[j, j]^2``. (The arrays come from numpy: it asks for huge pages, which makes first
    touching a large factor several times cheaper than an allocation in compiled code.)

    The columns of ``b (n, m)`` (``m`` may be 0) are solved forward, ``L y = b`` in place,
    as each column of ``L`` is formed: the second half, :func:`band_cholesky_back`, then
    finishes ``A^-1 b``, and a Newton step reads its factor once less (a long chain's factor
    does not fit in cache).

    Right-looking, with the copy of ``A`` folded in: column ``j + u`` is read from ``ab``
    just before step ``j`` first updates it, so ``A`` is streamed once and ``L`` written once.
    For narrow bands this beats ``dpbtrf``, which makes BLAS calls per column (and wants
    column-major storage, a copy). ``dpbtrf`` is the reference the tests hold it against."""
    n = ab.shape[1]
    lo, hi = np.inf, 0.0
    for j in range(min(u, n)):
        for k in range(u + 1):
            cb[k, j] = ab[u + k, j]
    for j in range(n):
        if j + u < n:  # the column that step j reaches first
            for k in range(u + 1):
                cb[k, j + u] = ab[u + k, j + u]
        d = cb[0, j]
        if not d > 0.0:
            return j, lo, hi
        lo, hi = min(lo, d), max(hi, d)
        d = np.sqrt(d)
        cb[0, j] = d
        r = 1.0 / d
        inv[j] = r
        m = min(u, n - 1 - j)
        if u <= NARROW:  # the same loops with a constant bound: unrolled, 1.6x faster at u = 5
            _cholesky_column(cb, j, m, r, NARROW)
        else:
            _cholesky_column(cb, j, m, r, m)
        for q in range(b.shape[1]):  # y_j, and its share of the rows below
            y = b[j, q] * r
            b[j, q] = y
            for k in range(1, m + 1):
                b[j + k, q] -= cb[k, j] * y
    return -1, lo, hi


@jit.jit(inline=True)
def _cholesky_column(cb, j, m, r, bound):
    """Step ``j`` of :func:`band_cholesky_factor` past the pivot: scale column ``j`` of ``L``
    by ``r = 1 / L[j, j]`` and subtract its outer product from the ``m`` columns after it.
    ``bound >= m`` caps the loops: a compile-time constant lets them be unrolled."""
    for k in range(1, bound + 1):
        if k > m:
            break
        cb[k, j] *= r
    for a in range(1, bound + 1):
        if a > m:
            break
        la = cb[a, j]
        for b in range(a, bound + 1):
            if b > m:
                break
            cb[b - a, j + a] -= cb[b, j] * la


@jit.jit
def dense_cyclic_factor(A, most_cols, most_u):
    """:func:`factorize_cyclic` of a small dense symmetric ``A`` in one compiled call: the band
    half-width ``u`` (the largest ``|i - j|`` up to ``n/2`` of an entry), the columns ``cols``
    holding entries farther out (the corners), the Cholesky factor ``(cb, inv)`` of the band
    part, ``Y = B^-1 W`` with the rows ``spans`` where its columns are nonzero, and
    ``S = (I + Z^T Y)^-1``. The first value is 0, or 1 where the pattern is not worth it
    (``n < 8``, more than ``most_cols`` corner columns, ``u > most_u``) or the band part is not
    definite, or ``I + Z^T Y`` is singular: the caller then takes the general route, which
    says which. The Python route of :func:`factorize_cyclic` is the reference."""
    n = A.shape[0]
    half = n // 2
    u, corner = 0, np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for j in range(n):
            if A[i, j] != 0.0:
                if abs(i - j) <= half:
                    u = max(u, abs(i - j))
                else:
                    corner[j] = True
    cols = np.flatnonzero(corner)
    r = cols.size
    cb, inv = np.empty((u + 1, n)), np.empty(n)
    Y, S, spans = np.zeros((n, r)), np.zeros((r, r)), np.zeros((r, 2), dtype=np.intp)
    if n < 8 or r > most_cols or u > most_u:
        return 1, cb, inv, cols, Y, S, spans
    ab = np.zeros((2 * u + 1, n))
    for j in range(n):
        for k in range(min(u, n - 1 - j) + 1):
            ab[u + k, j] = A[j + k, j]
    first, lo, hi = band_cholesky_factor(ab, u, cb, inv, np.zeros((n, 0)))
    if first >= 0 or not (np.isfinite(hi) and lo > 64 * EPS * hi):  # as Factorization does
        return 1, cb, inv, cols, Y, S, spans
    for q in range(r):  # W = A[:, cols] - B[:, cols]: the corner entries of each column
        spans[q, 0], spans[q, 1] = n, 0
        for i in range(n):
            if abs(i - cols[q]) > half and A[i, cols[q]] != 0.0:
                Y[i, q] = A[i, cols[q]]
                spans[q, 0], spans[q, 1] = min(spans[q, 0], i), i + 1
    band_cholesky_solve_decaying(cb, inv, Y, spans)
    for i in range(r):  # S = (I + Y[cols])^-1 by Gauss-Jordan with partial pivoting
        S[i, i] = 1.0
    C = np.empty((r, r))
    for i in range(r):
        for j in range(r):
            C[i, j] = Y[cols[i], j] + (1.0 if i == j else 0.0)
    for j in range(r):
        p = j
        for i in range(j + 1, r):
            if abs(C[i, j]) > abs(C[p, j]):
                p = i
        if not abs(C[p, j]) > 0.0:
            return 1, cb, inv, cols, Y, S, spans
        for k in range(r):
            C[j, k], C[p, k] = C[p, k], C[j, k]
            S[j, k], S[p, k] = S[p, k], S[j, k]
        d = 1.0 / C[j, j]
        for k in range(r):
            C[j, k] *= d
            S[j, k] *= d
        for i in range(r):
            if i != j and C[i, j] != 0.0:
                c = C[i, j]
                for k in range(r):
                    C[i, k] -= c * C[j, k]
                    S[i, k] -= c * S[j, k]
    return 0, cb, inv, cols, Y, S, spans


@jit.jit
def band_lu_factor(ab, u, lu, tiny):
    """``A = L U`` without pivoting for a band matrix in LAPACK general band storage ``ab``
    (``ab[u + i - j, j] = A[i, j]``, ``u`` sub- and super-diagonals), written into ``lu`` of the
    same shape (unit lower ``L`` below the diagonal, ``U`` on and above it; ``ab`` is left as it
    is). Returns -1, or the first column whose pivot is below ``tiny`` times the largest
    entry of its column in magnitude (the caller then takes a pivoting solver).

    For the step matrices of implicit dynamics (a mass term plus a stiffness whose symmetric
    part is positive), which need no pivoting; LAPACK's ``gbtrf``, with partial pivoting, is
    the reference the tests hold it against."""
    n = ab.shape[1]
    for k in range(ab.shape[0]):  # loops: a slice copy compiles numba's shape-mismatch message (seconds)
        for j in range(n):
            lu[k, j] = ab[k, j]
    for j in range(n):
        top = 0.0
        for i in range(max(0, j - u), min(n, j + u + 1)):
            top = max(top, abs(lu[u + i - j, j]))
        d = lu[u, j]
        if not abs(d) > tiny * top:
            return j
        r = 1.0 / d
        m = min(u, n - 1 - j)
        for i in range(j + 1, j + m + 1):
            lu[u + i - j, j] *= r
        for k in range(j + 1, j + m + 1):  # row j of U times column j of L, into the trailing block
            ujk = lu[u + j - k, k]
            if ujk == 0.0:
                continue
            for i in range(j + 1, j + m + 1):
                lu[u + i - k, k] -= lu[u + i - j, j] * ujk
    return -1


@jit.jit
def band_lu_solve(lu, u, b):
    """Solve ``L U y = b`` in place, ``b (n,)``, with the factor of :func:`band_lu_factor`."""
    n = lu.shape[1]
    for i in range(n):
        s = b[i]
        for k in range(max(0, i - u), i):
            s -= lu[u + i - k, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, min(n, i + u + 1)):
            s -= lu[u + i - k, k] * b[k]
        b[i] = s / lu[u, i]
