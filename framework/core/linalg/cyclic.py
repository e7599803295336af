"""Cyclic banded systems (rings): the band factorised, the corners by a Woodbury correction."""
from __future__ import annotations

import numpy as np

from .storage import SingularMatrixError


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

    def __init__(self, band, cols: np.ndarray, Y: np.ndarray, S: np.ndarray, spans=None):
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


def woodbury(band, rows, cols_all, vals) -> CyclicBanded:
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
