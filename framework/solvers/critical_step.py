"""Stability limits: the critical time step of explicit integration.

``dt_crit = 2 / omega_max`` for central difference, with ``omega_max`` bounded above by
the largest element frequency: for consistently assembled ``K`` and ``M``,
``lambda_max(K, M) <= max_e lambda_max(K_e, M_e)`` (Irons' element eigenvalue
theorem), so a step chosen from the bound is safe. Groups without stiffness (point
masses) only add inertia and lower the frequencies, so they are left out.
"""
from __future__ import annotations

import math

from ..core.errors import StabilityError
from ..core.linalg import SingularMatrixError


def element_frequency_bound(model, x=None) -> float:
    """Upper bound on ``omega_max`` of the linearised system at ``x`` (default the initial
    state): the largest of the groups' :meth:`~ElementGroup.frequency_bound`."""
    x = model.x0 if x is None else x
    omega2 = 0.0
    for g in model.groups:
        try:
            omega2 = max(omega2, g.frequency_bound(x))
        except SingularMatrixError:
            note = g.singular_mass_note()
            raise StabilityError(f"element masses of {g.name} are singular"
                                 + (f" ({note})" if note else "")
                                 + ": every explicit step is unstable for the mode without inertia") from None
    return math.sqrt(max(omega2, 0.0))


def critical_time_step(model, x=None) -> float:
    """``2 / omega_max`` (inf for a model without stiffness)."""
    omega = element_frequency_bound(model, x)
    return math.inf if omega == 0.0 else 2.0 / omega
