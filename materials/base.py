"""The material contract: a dimensionless law ``g*(a)`` in the stretch ``a``.

A string element multiplies it by its stiffness ``P`` to get the tension,
``T = P g*(a)`` (eqn A9). A material never sees nodes; it works elementwise on arrays
of stretch. Subclasses with a ``name`` are found through the ``cosserat.materials``
entry-point group.
"""
from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from . import compiled


@attrs.frozen
class Material:
    """Base class of every ``g*`` law.

    Subclasses implement :meth:`response` and :meth:`energy`; fields may be scalars
    or arrays of shape ``(n_elems,)`` that broadcast against the stretch.
    """

    name: ClassVar[str] = "material"
    description: ClassVar[str] = ""

    def response(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Law and its derivative.

        Parameters
        ----------
        a : ndarray, shape (n_elems,)
            Stretch, ``a > 0``.

        Returns
        -------
        g, dg : ndarray, shape (n_elems,)
            ``g*(a)`` and ``dg*/da``.
        """
        raise NotImplementedError

    def energy(self, a: np.ndarray) -> np.ndarray:
        """Energy per unit ``P`` and reference length: ``integral_1^a g*(s) ds``, shape (n_elems,)."""
        raise NotImplementedError

    def scalar_law(self):
        """This law in plain scalar arithmetic, for the compiled kernels: a function
        ``g(a)`` of one float, or a tuple ``(g, dg)`` or ``(g, dg, energy)`` of such functions
        (closures over the law's fields), or None (the default: no compiled form). Without
        ``dg`` the slope is taken by complex step, without ``energy`` by quadrature of ``g``.
        """
        return None

    def compiled(self):
        """This law's record (:class:`~cosserat_strings.materials.compiled.ClosedLaw`, ``TableLaw``
        or ``FunctionLaw``) for the
        compiled kernels, or None (then the elements keep their numpy route and the run says
        so once). The default compiles :meth:`scalar_law`; :meth:`response` is the reference
        the compiled functions are checked against where they are made."""
        return compiled.memo(self, self._compile)

    def _compile(self):
        funcs = self.scalar_law()
        if funcs is None:
            compiled.numpy_route(type(self).__name__, "it defines no scalar_law()")
            return None
        return compiled.compile_checked(self, type(self).__name__, *(funcs if isinstance(funcs, tuple) else (funcs,)))

    def __call__(self, a):
        return self.response(np.asarray(a, dtype=float))[0]
