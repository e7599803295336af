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

    def compiled(self):
        """``(code, slack)`` of this law in :func:`materials.compiled.law` for compiled element
        kernels, or None (then the elements keep their numpy route). :meth:`response` is the
        reference."""
        return None

    def __call__(self, a):
        return self.response(np.asarray(a, dtype=float))[0]
