"""Linear solves: dense LU for tiny systems, banded Cholesky/LU for chains, sparse LU otherwise.

A system matrix is one of: a dense ``ndarray``; a :class:`BandedMatrix` (LAPACK band
storage); or a scipy sparse matrix. :func:`factorize` picks the solver that fits.
"""
from __future__ import annotations

import sys

import numpy as np

from . import jit
import scipy.linalg.lapack as lapack
import scipy.sparse
import scipy.sparse.linalg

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
    if first >= 0 or not (np.isfinite(hi) and lo > 64 * _EPS * hi):  # as Factorization does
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
    lu[:] = ab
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


class _Recycled:
    """Large work arrays handed out again once nothing refers to them any more.

    A Newton iteration on a long chain factorises a tangent the size of the band; a fresh
    array of that size costs the kernel a page-zeroing pass (a quarter of the factorisation
    at 10^6 points). An array goes back out only when this pool holds its sole reference, so
    a factor still held anywhere (a solver reusing its tangent, a view of it) is never
    overwritten. At most ``keep`` arrays are kept; smaller ones are not pooled (the
    allocator recycles those itself).
    """

    def __init__(self, keep: int = 4, min_bytes: int = 32 << 20):
        self.keep, self.min_bytes, self._arrays = keep, min_bytes, []

    def empty(self, shape) -> np.ndarray:
        size = int(np.prod(shape))
        if 8 * size < self.min_bytes:
            return np.empty(shape)
        idle = [i for i in range(len(self._arrays)) if self._idle(i)]
        for i in idle:
            if self._arrays[i].size == size:
                return self._arrays[i].reshape(shape)  # a view: it keeps the array referenced while in use
        a = np.empty(size)
        if len(self._arrays) >= self.keep and idle:
            del self._arrays[idle[0]]
        if len(self._arrays) < self.keep:
            self._arrays.append(a)
        return a.reshape(shape)

    def _idle(self, i) -> bool:
        return sys.getrefcount(self._arrays[i]) <= 2  # the list's and getrefcount's own


_recycled = _Recycled()

#: Band half-widths up to this are factorised by the compiled banded Cholesky.
COMPILED_BAND_MAX = 32

#: Systems up to this size are assembled and solved densely: faster there.
DENSE_MAX = 200

_EPS = np.finfo(float).eps


class SingularMatrixError(ArithmeticError):
    """The matrix has no usable factorisation (a zero or vanishing pivot)."""


class BandedMatrix:
    """A square matrix in LAPACK band storage: ``ab[u + i - j, j] = A[i, j]`` for ``|i - j| <= u``.

    Parameters
    ----------
    ab : ndarray, shape (2 u + 1, n)
    u : int
        Half-bandwidth (equal upper and lower).
    symmetric : bool
        Whether the caller knows ``A`` to be symmetric (then Cholesky is tried first).
    lower : bool
        Only the diagonal and the rows below it (``ab[u:]``) are set, ``A`` being symmetric:
        Cholesky reads no more. The rows above are filled from them in place
        (:meth:`complete`) the first time something needs them.
    """

    def __init__(self, ab: np.ndarray, u: int, symmetric: bool = False, lower: bool = False):
        if lower and not symmetric:
            raise ValueError("a band matrix given by its lower half must be symmetric")
        self.ab, self.u, self.symmetric, self.lower = ab, int(u), symmetric, lower
        self.shape = (ab.shape[1], ab.shape[1])

    def complete(self) -> "BandedMatrix":
        """Fill the rows above the diagonal from those below (``A[j, j + k] = A[j + k, j]``) where
        only the lower half was given; the matrix itself."""
        if self.lower:
            u, n = self.u, self.shape[0]
            for k in range(1, u + 1):
                self.ab[u - k, k:] = self.ab[u + k, :n - k]
                self.ab[u - k, :k] = 0.0
            self.lower = False
        return self

    @classmethod
    def from_matrix(cls, A, u: int, symmetric: bool = False) -> "BandedMatrix":
        """A dense or scipy sparse matrix whose entries lie within ``u`` of the diagonal, in band
        storage (entries outside the band are an error)."""
        coo = scipy.sparse.coo_matrix(A)
        if coo.nnz and int(np.abs(coo.row - coo.col).max()) > u:
            raise ValueError(f"the matrix has entries beyond the half-bandwidth {u}")
        ab = np.zeros((2 * u + 1, coo.shape[1]))
        np.add.at(ab, (u + coo.row - coo.col, coo.col), coo.data)
        return cls(ab, u, symmetric)

    def diagonal(self):
        return self.ab[self.u]

    def toarray(self):
        self.complete()
        n, u = self.shape[0], self.u
        A = np.zeros((n, n))
        for k in range(-u, u + 1):
            diag = self.ab[u - k, max(k, 0): n + min(k, 0)]
            A += np.diag(diag, k)
        return A

    def __matmul__(self, v):
        self.complete()
        n, u = self.shape[0], self.u
        out = np.zeros(n)
        for k in range(-u, u + 1):  # A[i, i + k] = ab[u - k, i + k]
            lo, hi = max(0, -k), min(n, n - k)
            out[lo:hi] += self.ab[u - k, lo + k: hi + k] * v[lo + k: hi + k]
        return out

    def tocsr(self) -> scipy.sparse.csr_matrix:
        self.complete()
        n, u = self.shape[0], self.u
        rows, cols, vals = [], [], []
        for k in range(-u, u + 1):
            lo, hi = max(0, -k), min(n, n - k)
            rows.append(np.arange(lo, hi))
            cols.append(np.arange(lo + k, hi + k))
            vals.append(self.ab[u - k, lo + k: hi + k])
        return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                       shape=self.shape)


class CyclicBandedMatrix(BandedMatrix):
    """A band matrix plus a few entries far from the diagonal (the corners of a closed ring):
    ``A = band(ab, u) + sum_k corner_vals[k] e_{corner_rows[k]} e_{corner_cols[k]}^T``.
    Factorised by :class:`CyclicBanded` (banded factor and a low-rank correction)."""

    def __init__(self, ab, u, corner_rows, corner_cols, corner_vals, symmetric=False):
        super().__init__(ab, u, symmetric)
        self.corner_rows, self.corner_cols, self.corner_vals = corner_rows, corner_cols, corner_vals

    def toarray(self):
        A = super().toarray()
        np.add.at(A, (self.corner_rows, self.corner_cols), self.corner_vals)
        return A

    def __matmul__(self, v):
        out = super().__matmul__(v)
        np.add.at(out, self.corner_rows, self.corner_vals * v[self.corner_cols])
        return out

    def tocsr(self):
        corners = scipy.sparse.csr_matrix((self.corner_vals, (self.corner_rows, self.corner_cols)), shape=self.shape)
        return super().tocsr() + corners


def _check_pivots(pivots, what):
    pivots = np.abs(pivots)
    if pivots.size:
        lo, hi = pivots.min(), pivots.max()
        if not (np.isfinite(hi) and lo > 64 * _EPS * hi):
            raise SingularMatrixError(f"vanishing pivot in {what}")


def _empty_lu():
    return np.zeros((0, 0)), np.zeros(0, dtype=np.int32)


def _band_only(cb, inv=None):
    """The compiled form of a banded Cholesky factor without corners."""
    cb = np.ascontiguousarray(cb)
    return (cb, 1.0 / cb[0] if inv is None else inv, np.zeros(0, dtype=np.intp), np.zeros((cb.shape[1], 0)), np.zeros((0, 0)),
            np.zeros((0, 2), dtype=np.intp))


class Factorization:
    """A factorisation with ``solve(b)``; build it with :func:`factorize`. ``kind`` says which."""

    def __init__(self, A, rhs=None):
        n = A.shape[0]
        self.n = n
        self._compiled = None
        self.first_solution = None  # A^-1 rhs, where the kind solves it along (factorize_solve)
        if n == 0:
            self.kind = "empty"
            self._solve = lambda b: np.zeros_like(b)
        elif isinstance(A, CyclicBandedMatrix):
            cyclic = _woodbury(Factorization(BandedMatrix(A.ab, A.u, A.symmetric)), A.corner_rows, A.corner_cols,
                               A.corner_vals)
            self.kind, self._solve = cyclic.kind, cyclic.solve
            parts = cyclic.compiled()
            self._compiled = None if parts is None else (*_empty_lu(), parts)
        elif isinstance(A, BandedMatrix):
            self._banded(A, rhs)
        elif scipy.sparse.issparse(A) and n > DENSE_MAX:
            self._sparse(A)
        else:
            self._dense(A.toarray() if scipy.sparse.issparse(A) else np.asarray(A))

    def _dense(self, dense):
        self.kind = "dense-lu"
        lu, piv, info = lapack.dgetrf(dense)
        if info != 0:
            raise SingularMatrixError(f"dense LU: zero pivot at row {info}")
        _check_pivots(np.diag(lu), "dense LU")
        self._compiled = (np.ascontiguousarray(lu), piv.astype(np.int32), _band_only(np.ones((1, 0))))
        getrs = lapack.dgetrs
        self._solve = lambda b: getrs(lu, piv, b)[0]

    def _sparse(self, A):
        cyclic = factorize_cyclic(A, symmetric=None, fallback=False)
        if cyclic is not None:  # banded but for corners (closed rings): banded cost per point
            self.kind, self._solve = cyclic.kind, cyclic.solve
            return
        self.kind = "sparse-lu"
        try:
            lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(A))
        except RuntimeError as exc:
            raise SingularMatrixError(str(exc)) from None
        _check_pivots(lu.U.diagonal(), "sparse LU")
        self._solve = lu.solve

    def _banded(self, A, rhs=None):
        u, ab = A.u, A.ab
        if A.symmetric:
            compiled = jit.available() and u <= COMPILED_BAND_MAX
            if compiled:
                cb, inv = _recycled.empty((u + 1, ab.shape[1])), np.empty(ab.shape[1])
                y = (np.zeros((ab.shape[1], 0)) if rhs is None
                     else np.array(rhs, dtype=float, order="C").reshape(ab.shape[1], -1))
                first, lo, hi = band_cholesky_factor(np.ascontiguousarray(ab, dtype=float), u, cb, inv, y)
                info = first + 1
                if info == 0 and y.shape[1]:
                    band_cholesky_back(cb, inv, y)
                    self.first_solution = y.reshape(np.shape(rhs))
                if info == 0 and not (np.isfinite(hi) and lo > 64 * _EPS * hi):
                    raise SingularMatrixError("vanishing pivot in banded Cholesky")
            else:
                cb, info = lapack.dpbtrf(ab[u:], lower=1)
                if info == 0:  # (a failed factor's pivots may be zero: no 1 / 0 taken of them)
                    _check_pivots(cb[0] ** 2, "banded Cholesky")
                    inv = 1.0 / cb[0]
            if info == 0:
                self._cholesky(cb, inv, compiled)
                return
        # general band LU: LAPACK wants u extra rows on top for the fill-in
        n = A.shape[0]
        work = np.zeros((3 * u + 1, n))
        work[u:] = A.complete().ab
        lub, piv, info = lapack.dgbtrf(work, u, u)
        if info != 0:
            raise SingularMatrixError(f"banded LU: zero pivot at row {info}")
        _check_pivots(lub[2 * u], "banded LU")
        self.kind = "banded-lu"
        self._solve = lambda b: lapack.dgbtrs(lub, u, u, b, piv)[0]

    def _cholesky(self, cb, inv, compiled=True):
        self.kind = "banded-cholesky"
        self.cholesky_band = cb  # L in LAPACK lower band storage, for compiled solvers
        self.cholesky_inv = inv  # 1 / cb[0]
        self._compiled = (*_empty_lu(), _band_only(cb, inv))
        self._solve = self._band_solver(cb, inv) if compiled else (lambda b: lapack.dpbtrs(cb, b, lower=1)[0])

    @classmethod
    def from_cholesky_band(cls, cb, inv) -> "Factorization":
        """The factorisation of a band matrix by its Cholesky factor, already computed
        (``cb`` in LAPACK lower band storage, ``inv = 1 / cb[0]``)."""
        self = cls.__new__(cls)
        self.n, self.first_solution = cb.shape[1], None
        self._cholesky(cb, inv)
        return self

    @staticmethod
    def _band_solver(cb, inv):
        def solve(b):
            y = np.array(b, dtype=float, order="C")
            band_cholesky_solve(cb, inv, y.reshape(y.shape[0], -1))
            return y
        return solve

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._solve(b)

    def compiled(self):
        """``(lu, piv, cyclic)`` for :func:`~cosserat_strings.framework.solvers.compiled.tangent_solve`:
        a dense LU, or a banded Cholesky factor with its corner correction; None for the
        kinds compiled code does not solve with (banded or sparse LU)."""
        return self._compiled

    def solve_decaying(self, B: np.ndarray, overwrite: bool = False, nonzero=None):
        """``A^-1 B`` for right-hand sides whose solutions decay by hundreds of orders of
        magnitude (the corner columns of a ring), and the span ``(first, last + 1)`` of each
        solution column's nonzero rows: the compiled banded Cholesky solve flushes what
        would be subnormal to zero and stops where the solution has vanished, which LAPACK
        does not (and slows to a crawl). ``overwrite`` lets a C-ordered float ``B`` take the
        solution; ``nonzero[q] = (first, last + 1)``, where given, bounds the rows where
        column ``q`` of ``B`` is nonzero (else they are searched)."""
        if self.kind == "banded-cholesky" and jit.available():
            Y = (np.asarray if overwrite else np.array)(B, dtype=float, order="C")
            cb = np.ascontiguousarray(self.cholesky_band)
            spans = np.tile(np.array([0, self.n], dtype=np.intp), (Y.shape[1], 1)) if nonzero is None \
                else np.array(nonzero, dtype=np.intp)
            band_cholesky_solve_decaying(cb, self.cholesky_inv, Y, spans)
            return Y, spans
        Y = self.solve(B)
        spans = np.zeros((Y.shape[1], 2), dtype=np.intp)
        for q in range(Y.shape[1]):
            rows = np.flatnonzero(Y[:, q])
            spans[q] = (rows[0], rows[-1] + 1) if rows.size else (0, 0)
        return Y, spans


def factorize(A) -> Factorization:
    """Factorise a square matrix (dense, banded or sparse); raises :class:`SingularMatrixError`."""
    return Factorization(A)


def factorize_solve(A, b):
    """``(factorize(A), A^-1 b)``, as a Newton step wants them: a banded Cholesky factor
    solves forward while it is formed, so the factor is read once for this solve instead of
    twice (measured on a 10^6-point chain: factor and solve 140 -> 118 ms, 9 % of its Newton
    iteration)."""
    fac = Factorization(A, rhs=b)
    y, fac.first_solution = fac.first_solution, None
    return fac, (fac.solve(b) if y is None else y)


class CyclicBanded:
    """The factorisation of a matrix that is banded but for a few corner entries, as the
    matrices of a closed ring are: ``A = B + W Z^T`` with ``B`` the band part (half-width
    ``u``), ``Z`` selecting the ``r`` columns that hold entries outside the band and
    ``W = A[:, cols] - B[:, cols]`` (Sherman-Morrison-Woodbury). A solve is one banded
    solve and a rank-``r`` correction, ``O(n (u + r))``.

    Build it with :func:`factorize_cyclic`; ``band`` (the factor of ``B``), ``cols``, ``Y = B^-1 W``,
    the rows ``spans[i] = (first, last + 1)`` where column ``i`` of ``Y`` is nonzero, and
    ``S = (I + Z^T Y)^-1`` are kept for compiled solvers. The columns of ``Y`` decay away
    from the corners, so the correction costs their spans, not ``n r``.
    """

    def __init__(self, band: "Factorization", cols: np.ndarray, Y: np.ndarray, S: np.ndarray, spans=None):
        self.band, self.cols, self.Y, self.S = band, cols, Y, S
        self.spans = np.tile([0, band.n], (cols.size, 1)) if spans is None else np.asarray(spans, dtype=np.intp)
        self.kind = f"cyclic-{band.kind}"
        self.n = band.n

    def compiled(self):
        """``(cb, inv, cols, Y, S)`` for compiled solvers (``inv = 1 / cb[0]``), or None unless
        the band part is a banded Cholesky factor."""
        if self.band.kind != "banded-cholesky":
            return None
        cb = np.ascontiguousarray(self.band.cholesky_band)
        return (cb, self.band.cholesky_inv, self.cols.astype(np.intp), np.ascontiguousarray(self.Y), np.ascontiguousarray(self.S),
                self.spans)

    def solve(self, b: np.ndarray) -> np.ndarray:
        y = self.band.solve(b)
        if self.cols.size:
            y = np.array(y, dtype=float)
            z = self.S @ y[self.cols]
            for i, (first, last) in enumerate(self.spans):  # each column of Y where it is nonzero
                y[first:last] -= np.multiply.outer(self.Y[first:last, i], z[i]) if y.ndim > 1 else self.Y[first:last, i] * z[i]
        return y


def factorize_cyclic(A, symmetric: bool | None = True, fallback: bool = True):
    """Factorise a sparse or dense square ``A`` as banded plus corners where that is cheap
    (a :class:`BandedMatrix` or :class:`CyclicBandedMatrix` gives them itself),
    as :class:`CyclicBanded`; otherwise (no band structure) by :func:`factorize`, or None
    with ``fallback=False``.

    The band half-width is the largest ``|i - j|`` up to ``n/2``; entries farther out are the
    corners. Worth it when the band is narrow (``u <= n/8``) and the corners touch at most
    ``max(8, n/16)`` columns. ``symmetric`` None tells from the entries (then a symmetric
    band part is factorised by Cholesky first).
    """
    if isinstance(A, BandedMatrix):  # the band and the corners are given
        band = factorize(BandedMatrix(A.ab, A.u, A.symmetric if symmetric is None else symmetric))
        if isinstance(A, CyclicBandedMatrix):
            return _woodbury(band, A.corner_rows, A.corner_cols, A.corner_vals)
        return _woodbury(band, *(np.zeros(0, dtype=np.intp),) * 2, np.zeros(0))
    n = A.shape[0]
    most_cols, most_u = max(8, n // 16), max(8, n // 8)  # where band plus corners pays
    if isinstance(A, np.ndarray) and symmetric is True and jit.available():
        bad, cb, inv, cols, Y, S, spans = dense_cyclic_factor(np.ascontiguousarray(A, dtype=float), most_cols, most_u)
        if not bad:  # one compiled call (the steps below cost some 25 numpy calls: 56 us at n = 22)
            return CyclicBanded(Factorization.from_cholesky_band(cb, inv), cols, Y, S, spans)
    if isinstance(A, np.ndarray):
        rows, cols_all = np.nonzero(A)
        vals = A[rows, cols_all]
    else:
        coo = scipy.sparse.coo_matrix(A)
        keep = coo.data != 0
        rows, cols_all, vals = coo.row[keep], coo.col[keep], coo.data[keep]
    off = np.abs(rows - cols_all)
    near = off <= n // 2
    u = int(off[near].max(initial=0))
    corner = ~near
    cols = np.unique(cols_all[corner])
    if n < 8 or cols.size > most_cols or u > most_u:
        return factorize(A) if fallback else None
    ab = np.zeros((2 * u + 1, n))
    ab[u + rows[near] - cols_all[near], cols_all[near]] = vals[near]
    if symmetric is None:  # ab[u + k, j] = A[j + k, j] against ab[u - k, j + k] = A[j, j + k]
        symmetric = all(np.array_equal(ab[u + k, :n - k], ab[u - k, k:]) for k in range(1, u + 1))
        if symmetric and cols.size:
            P = scipy.sparse.coo_matrix((vals[corner], (rows[corner], cols_all[corner])), shape=(n, n))
            symmetric = abs(P - P.T).max() == 0
    return _woodbury(factorize(BandedMatrix(ab, u, symmetric)), rows[corner], cols_all[corner], vals[corner])


def _woodbury(band, rows, cols_all, vals) -> CyclicBanded:
    """:class:`CyclicBanded` from the band factor and the corner entries ``(rows, cols, vals)``."""
    n = band.n
    cols = np.unique(cols_all)
    if not cols.size:
        return CyclicBanded(band, cols, np.zeros((n, 0)), np.zeros((0, 0)))
    W = np.zeros((n, cols.size))
    q = np.searchsorted(cols, cols_all)
    np.add.at(W, (rows, q), vals)
    nonzero = np.zeros((cols.size, 2), dtype=np.intp)
    nonzero[:, 0] = n
    np.minimum.at(nonzero[:, 0], q, rows)
    np.maximum.at(nonzero[:, 1], q, rows + 1)
    Y, spans = band.solve_decaying(W, overwrite=True, nonzero=nonzero)
    try:
        S = np.linalg.inv(np.eye(cols.size) + Y[cols])
    except np.linalg.LinAlgError:
        raise SingularMatrixError("cyclic banded: singular capacitance matrix") from None
    return CyclicBanded(band, cols, Y, S, spans)


def add_to_diagonal(A, mu: float):
    """``A + mu I`` in the storage of ``A``."""
    if isinstance(A, CyclicBandedMatrix):
        ab = A.ab.copy()
        ab[A.u] += mu
        return CyclicBandedMatrix(ab, A.u, A.corner_rows, A.corner_cols, A.corner_vals, A.symmetric)
    if isinstance(A, BandedMatrix):
        ab = A.ab.copy()
        ab[A.u] += mu
        return BandedMatrix(ab, A.u, A.symmetric, A.lower)
    if scipy.sparse.issparse(A):
        return A + mu * scipy.sparse.identity(A.shape[0], format="csr")
    return A + mu * np.eye(A.shape[0])


def diagonal(A) -> np.ndarray:
    return A.diagonal() if hasattr(A, "diagonal") else np.diag(A)


def positive_semidefinite(A, shift: float = 1e-8) -> bool | None:
    """Whether the symmetric ``A + shift max|diag A| I`` has a Cholesky factorisation
    (dense or banded; None where it cannot be told cheaply, for general sparse storage)."""
    mu = shift * max(float(np.abs(diagonal(A)).max(initial=0.0)), 1e-300)
    if isinstance(A, CyclicBandedMatrix):
        return None
    if isinstance(A, BandedMatrix):
        ab = A.ab[A.u:].copy()
        ab[0] += mu
        return lapack.dpbtrf(ab, lower=1)[1] == 0
    if scipy.sparse.issparse(A):
        return None
    try:
        np.linalg.cholesky(np.asarray(A) + mu * np.eye(A.shape[0]))
        return True
    except np.linalg.LinAlgError:
        return False
