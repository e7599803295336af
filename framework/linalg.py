"""Linear solves for Newton and the mass matrix: dense LU for tiny systems, sparse LU otherwise."""
from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

#: Systems up to this size are solved densely: a dense LU is faster there.
DENSE_MAX = 200


class SingularMatrixError(ArithmeticError):
    """The matrix has no usable LU factorisation (a zero or vanishing pivot)."""


class Factorization:
    """An LU factorisation with ``solve(b)``; build it with :func:`factorize`."""

    def __init__(self, A):
        n = A.shape[0]
        self.n = n
        if n == 0:
            self._solve = lambda b: np.zeros_like(b)
            return
        if n <= DENSE_MAX:
            dense = A.toarray() if scipy.sparse.issparse(A) else np.asarray(A)
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                try:
                    lu, piv = scipy.linalg.lu_factor(dense, check_finite=False)
                except (scipy.linalg.LinAlgWarning, ValueError) as exc:
                    raise SingularMatrixError(str(exc)) from None
            pivots = np.abs(np.diag(lu))
            if not np.all(np.isfinite(pivots)) or pivots.min() <= 64 * np.finfo(float).eps * max(pivots.max(), 1e-300):
                raise SingularMatrixError("vanishing pivot")
            self._solve = lambda b: scipy.linalg.lu_solve((lu, piv), b, check_finite=False)
        else:
            try:
                lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(A))
            except RuntimeError as exc:
                raise SingularMatrixError(str(exc)) from None
            diag = np.abs(lu.U.diagonal())
            if not np.all(np.isfinite(diag)) or diag.min() <= 64 * np.finfo(float).eps * max(diag.max(), 1e-300):
                raise SingularMatrixError("vanishing pivot")
            self._solve = lu.solve

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._solve(b)


def factorize(A) -> Factorization:
    """LU-factorise a square matrix (dense array or scipy sparse); raises :class:`SingularMatrixError`."""
    return Factorization(A)
