"""Statics of mooring lines: stiff lines by continuation in their stiffness, and the start at rest in water."""
from __future__ import annotations

import attrs

from ...framework.core.errors import SolverError
from ...framework.solvers import StaticSolver
from ...framework.solvers.static import stiffness_continuation


def solve_stiff_lines(model, soft_start, weight, stiffest, callbacks=()):
    """The static equilibrium of mooring lines of total wet weight ``weight`` whose stiffest
    has ``EA = stiffest``: where that is above ``StaticSolver.STIFF`` times the weight, the
    lines are solved first that stiff, from ``soft_start()``, and stiffened tenfold at a time
    (:func:`~cosserat_strings.framework.solvers.static.stiffness_continuation`): for a nearly
    inextensible line a start a little off in shape carries forces that dwarf the weight. The
    static solver's own strategies follow where that fails."""
    soft = StaticSolver.STIFF * weight
    if stiffest > soft:
        try:
            res, stages = stiffness_continuation(model, soft_start(), soft / stiffest, callbacks=callbacks)
            if not res.flags:
                return attrs.evolve(res, strategy=f"stiffness continuation ({stages} stiffnesses)")
        except SolverError:
            pass
    return StaticSolver(model).solve(callbacks)


def at_rest(model):
    """``model`` with each load as it acts at rest (:meth:`Load.at_rest`: the drag of a current on
    lines at rest, no damping), for the static equilibrium a run in water starts from."""
    return model.with_loads([ld for ld in (ld.at_rest() for ld in model.loads) if ld is not None])
