"""Small vibrations about an equilibrium: the generalised eigenproblem ``K v = omega^2 M v``."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ..core.validation import integer


def modes(model, x=None, k: int = 6, t: float = 0.0):
    """The ``k`` lowest natural frequencies and mode shapes about the state ``x`` (default ``x0``).

    ``K`` includes the tangent of configuration-dependent loads. Dense for small models,
    shift-invert Lanczos (``eigsh``, sigma = 0) otherwise.

    Returns
    -------
    omega : ndarray, shape (k,)
    shapes : ndarray, shape (k, n_nodes, dim)
        Mass-normalised, constrained dofs zero.
    """
    k = integer("k", k, low=1, high=max(model.n_free - 1, 1))
    x = model.x0 if x is None else x
    asm = model.assembler()
    K = asm.internal_force_and_stiffness(x)[1].copy()
    Kext = asm.external_tangent(x, t)
    if Kext is not None:
        K = K - Kext
    M = asm.mass()
    if model.n_free <= 400:
        A, B = asm.csr(K).toarray(), asm.csr(M).toarray()
        lam, vec = scipy.linalg.eigh(0.5 * (A + A.T), B, subset_by_index=[0, k - 1])
    else:
        lam, vec = scipy.sparse.linalg.eigsh(asm.csr(K).tocsc(), k=k, M=asm.csr(M).tocsc(), sigma=0.0,
                                             which="LM")
        order = np.argsort(lam)
        lam, vec = lam[order], vec[:, order]
    shapes = np.stack([model.expand(v, np.zeros(len(model.fixed))) for v in vec.T])
    return np.sqrt(np.maximum(lam, 0.0)), shapes
