"""Factorisations: dense LU for tiny systems, banded Cholesky/LU for chains, sparse LU
otherwise, banded plus corners for rings; :func:`factorize` picks the one that fits."""
from __future__ import annotations

import numpy as np
import scipy.linalg.lapack as lapack
import scipy.sparse
import scipy.sparse.linalg

from .. import jit
from .buffers import recycled
from .cyclic import CyclicBanded, woodbury
from .kernels import (EPS, band_cholesky_back, band_cholesky_factor, band_cholesky_solve, band_cholesky_solve_decaying,
                      dense_cyclic_factor)
from .storage import BandedMatrix, CyclicBandedMatrix, SingularMatrixError, diagonal


#: Band half-widths up to this are factorised by the compiled banded Cholesky.
COMPILED_BAND_MAX = 32

#: Systems up to this size are assembled and solved densely: faster there.
DENSE_MAX = 200



def _check_pivots(pivots, what):
    pivots = np.abs(pivots)
    if pivots.size:
        lo, hi = pivots.min(), pivots.max()
        if not (np.isfinite(hi) and lo > 64 * EPS * hi):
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
            cyclic = woodbury(Factorization(BandedMatrix(A.ab, A.u, A.symmetric)), A.corner_rows, A.corner_cols,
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
                cb, inv = recycled.empty((u + 1, ab.shape[1])), np.empty(ab.shape[1])
                y = (np.zeros((ab.shape[1], 0)) if rhs is None
                     else np.array(rhs, dtype=float, order="C").reshape(ab.shape[1], -1))
                first, lo, hi = band_cholesky_factor(np.ascontiguousarray(ab, dtype=float), u, cb, inv, y)
                info = first + 1
                if info == 0 and y.shape[1]:
                    band_cholesky_back(cb, inv, y)
                    self.first_solution = y.reshape(np.shape(rhs))
                if info == 0 and not (np.isfinite(hi) and lo > 64 * EPS * hi):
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
            return woodbury(band, A.corner_rows, A.corner_cols, A.corner_vals)
        return woodbury(band, *(np.zeros(0, dtype=np.intp),) * 2, np.zeros(0))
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
    return woodbury(factorize(BandedMatrix(ab, u, symmetric)), rows[corner], cols_all[corner], vals[corner])
