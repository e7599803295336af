"""Linear algebra: the system matrices' storage, their factorisations and the compiled band kernels.

A system matrix is one of: a dense ``ndarray``; a :class:`BandedMatrix` (LAPACK band
storage; :class:`CyclicBandedMatrix` adds a ring's corners); or a scipy sparse matrix.
:func:`factorize` picks the solver that fits.

- :mod:`.kernels`: the compiled banded Cholesky and LU, their solves, the dense cyclic factor;
- :mod:`.storage`: band storage and what every storage answers (diagonal, shifts, scaled sums);
- :mod:`.factorization`: :class:`Factorization` and the entry points;
- :mod:`.cyclic`: banded plus corners by a Woodbury correction;
- :mod:`.buffers`: the pool of large work arrays.
"""
from .buffers import Recycled
from .cyclic import CyclicBanded
from .factorization import (COMPILED_BAND_MAX, DENSE_MAX, Factorization, factorize, factorize_cyclic, factorize_solve,
                            positive_semidefinite)
from .kernels import (NARROW, band_cholesky_back, band_cholesky_factor, band_cholesky_solve, band_cholesky_solve_decaying,
                      band_lu_factor, band_lu_solve, dense_cyclic_factor)
from .storage import BandedMatrix, CyclicBandedMatrix, SingularMatrixError, add_scaled, add_to_diagonal, diagonal

__all__ = ["Recycled", "CyclicBanded", "COMPILED_BAND_MAX", "DENSE_MAX", "Factorization", "factorize",
           "factorize_cyclic", "factorize_solve", "positive_semidefinite", "NARROW", "band_cholesky_back",
           "band_cholesky_factor", "band_cholesky_solve", "band_cholesky_solve_decaying", "band_lu_factor",
           "band_lu_solve", "dense_cyclic_factor", "BandedMatrix", "CyclicBandedMatrix", "SingularMatrixError",
           "add_scaled", "add_to_diagonal", "diagonal"]
