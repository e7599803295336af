"""The seam through which element groups plug compiled kernels into compiled framework code.

An element group that offers a compiled route returns a data record of its own type from
:meth:`ElementGroup.compiled_force` and registers, for that type, an implementation of
:func:`element_force` with ``numba.extending.overload``. The framework's compiled
functions are module-level (numba caches them across processes) and call the stub.
"""
from __future__ import annotations

from . import jit


def element_force(x, data, out):
    """Add the internal force of the element group described by ``data`` into ``out``; return
    the first element whose state is outside its domain (it is left unevaluated), else -1.

    A stub for compiled code: an element group that offers a compiled route returns a
    ``data`` record of its own type from :meth:`ElementGroup.compiled_force` and registers
    the implementation for that type with ``numba.extending.overload(element_force)``.
    Compiled loops are module-level functions, so numba caches them across processes.
    """
    raise NotImplementedError("no compiled force is registered for this element data")


@jit.jit
def add_element_force(x, data, out):
    """``out += f_int`` of the group described by ``data`` (nodal arrays (n_nodes, dim)); the
    first element outside its domain, or -1."""
    return element_force(x, data, out)
