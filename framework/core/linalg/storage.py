"""The storage of system matrices: LAPACK band storage, its cyclic variant, and what every storage answers."""
from __future__ import annotations

import numpy as np
import scipy.sparse

from .. import jit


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


def add_scaled(out, a, s: float) -> None:
    """``out += s a`` in place, for 1-D arrays of one size (views of flat matrix data): compiled,
    no temporary the size of ``a`` (the spinning string's ``K - lambda K_ext`` over 3.6e6
    band entries made one of 29 MB each Newton iteration)."""
    if jit.available():
        _add_scaled(out, a, s)
    else:
        out += s * a


@jit.jit
def _add_scaled(out, a, s):
    for i in range(out.size):
        out[i] += s * a[i]
