"""Stability limits: the critical time step of explicit integration.

``dt_crit = 2 / omega_max`` for central difference, with ``omega_max`` bounded above by
the largest element frequency: for consistently assembled ``K`` and ``M``,
``lambda_max(K, M) <= max_e lambda_max(K_e, M_e)`` (Irons' element eigenvalue
theorem), so a step chosen from the bound is safe. Groups without stiffness (point
masses) only add inertia and lower the frequencies, so they are left out.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.errors import StabilityError


def element_frequency_bound(model, x=None) -> float:
    """Upper bound on ``omega_max`` of the linearised system at ``x`` (default the initial state)."""
    x = model.x0 if x is None else x
    omega2 = 0.0
    for g in model.groups:
        K = g.force_and_stiffness(x)[1]
        if not np.any(K):
            continue
        M = g.mass()
        try:
            L = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            note = g.singular_mass_note()
            raise StabilityError(f"element masses of {g.name} are singular"
                                 + (f" ({note})" if note else "")
                                 + ": every explicit step is unstable for the mode without inertia") from None
        # eigenvalues of L^-1 K L^-T, all elements at once
        A = np.linalg.solve(L, np.linalg.solve(L, K).transpose(0, 2, 1))
        lam = np.linalg.eigvalsh(0.5 * (A + A.transpose(0, 2, 1)))
        omega2 = max(omega2, float(lam.max()))
    return math.sqrt(max(omega2, 0.0))


def critical_time_step(model, x=None) -> float:
    """``2 / omega_max`` (inf for a model without stiffness)."""
    omega = element_frequency_bound(model, x)
    return math.inf if omega == 0.0 else 2.0 / omega
