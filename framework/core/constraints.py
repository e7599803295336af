"""Kinematic constraints: fixed nodes, prescribed motion ``r(t)``, closing a ring.

A constraint owns a set of degrees of freedom (``node * dim + component``) and
prescribes their position, velocity and acceleration at time ``t``. The solvers
eliminate those dofs: the unknowns are the free dofs only.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import InputError
from .validation import finite_array


def chain_connectivity(n_nodes: int, closed: bool = False) -> np.ndarray:
    """Connectivity of a chain of two-node elements, shape (n_elems, 2).

    A closed ring is a chain whose last element joins the last node back to the
    first (``r_{N+1} = r_1``, eqn 34a): closure by connectivity, with no extra
    equation and no duplicated node.
    """
    if closed and n_nodes < 3:
        raise InputError("n_nodes", n_nodes, "at least 3 nodes for a closed ring")
    if n_nodes < 2:
        raise InputError("n_nodes", n_nodes, "at least 2 nodes for a chain")
    first = np.arange(n_nodes if closed else n_nodes - 1)
    return np.stack([first, (first + 1) % n_nodes], axis=1)


def _nodes(nodes, n_nodes):
    arr = np.atleast_1d(np.asarray(nodes))
    if arr.ndim != 1 or arr.size == 0 or not np.issubdtype(arr.dtype, np.integer):
        raise InputError("nodes", nodes, "a non-empty list of integer node numbers")
    if arr.min() < -n_nodes or arr.max() >= n_nodes:
        raise InputError("nodes", nodes, f"node numbers in [0, {n_nodes})")
    return np.mod(arr, n_nodes)


class Constraint:
    """Base class: ``dofs(model)`` and ``values(model, t) -> (x, v, a)`` over those dofs."""

    def dofs(self, model) -> np.ndarray:
        raise NotImplementedError

    def values(self, model, t: float):
        raise NotImplementedError

    def values_many(self, model, times):
        """``values`` at each of ``times (n,)``: ``(x, v, a)``, each (n, n_dofs of this constraint)."""
        rows = [self.values(model, float(t)) for t in times]
        n = len(self.dofs(model))
        return tuple(np.array([row[k] for row in rows]).reshape(len(rows), n) for k in range(3))


class Fixed(Constraint):
    """Nodes held at their reference position (or at ``at``), all or some components.

    Parameters
    ----------
    nodes : sequence of int
        Node numbers (negative numbers count from the end).
    components : sequence of int, optional
        Which coordinates to hold (default: all).
    at : array_like, shape (len(nodes), dim), optional
        Positions to hold; default the reference positions ``X``.
    """

    def __init__(self, nodes, components=None, at=None):
        self.nodes, self.components, self.at = nodes, components, at

    def _resolve(self, model):
        nodes = _nodes(self.nodes, model.n_nodes)
        comps = np.arange(model.dim) if self.components is None else np.atleast_1d(self.components)
        if comps.min() < 0 or comps.max() >= model.dim:
            raise InputError("components", self.components, f"coordinates in [0, {model.dim})")
        if self.at is not None:
            at = finite_array("at", self.at)
            if at.shape not in ((len(nodes), model.dim),) + (((model.dim,),) if len(nodes) == 1 else ()):
                raise InputError("at", f"array of shape {at.shape}", f"positions of shape ({len(nodes)}, {model.dim}): "
                                 "one point for each fixed node")
        return nodes, comps

    def dofs(self, model):
        nodes, comps = self._resolve(model)
        return (nodes[:, None] * model.dim + comps[None, :]).ravel()

    def values(self, model, t):
        nodes, comps = self._resolve(model)
        pos = model.X[nodes] if self.at is None else np.asarray(self.at, dtype=float).reshape(len(nodes), -1)
        x = pos[:, comps].ravel()
        zero = np.zeros_like(x)
        return x, zero, zero

    def values_many(self, model, times):
        x = self.values(model, 0.0)[0]
        n = np.size(times)
        return np.broadcast_to(x, (n, x.size)), np.zeros((n, x.size)), np.zeros((n, x.size))


class Prescribed(Constraint):
    """Nodes that follow a prescribed motion ``r(t)``, all components.

    Parameters
    ----------
    nodes : sequence of int
    position : callable
        ``position(t) -> ndarray, shape (len(nodes), dim)``.
    velocity, acceleration : callable, optional
        Their time derivatives; when missing they are taken by central
        differences of ``position`` (step ``h``), second-order accurate.
    """

    def __init__(self, nodes, position: Callable, velocity=None, acceleration=None, h=1e-5):
        if not callable(position):
            raise InputError("position", position, "a callable position(t) -> (n, dim) array")
        self.nodes, self.position = nodes, position
        self.velocity, self.acceleration, self.h = velocity, acceleration, h
        self.motion = None

    @classmethod
    def following(cls, node: int, motion) -> "Prescribed":
        """One node that follows a :class:`~cosserat_strings.framework.core.motion.Motion`, whose
        states at many times at once (:meth:`values_many`) come from one vectorised call."""
        out = cls([node], motion.position, motion.velocity, motion.acceleration)
        out.motion = motion
        return out

    def values_many(self, model, times):
        if self.motion is None:
            return super().values_many(model, times)
        return self.motion.states(times)

    def dofs(self, model):
        nodes = _nodes(self.nodes, model.n_nodes)
        return (nodes[:, None] * model.dim + np.arange(model.dim)).ravel()

    def values(self, model, t):
        h = self.h
        n = len(_nodes(self.nodes, model.n_nodes))

        def pos(s):
            p = np.asarray(self.position(s), dtype=float)
            if p.shape != (n, model.dim) or not np.all(np.isfinite(p)):
                raise InputError("position", f"value of shape {p.shape} at t={s:g}",
                                 f"a finite array of shape ({n}, {model.dim})")
            return p

        x = pos(t)
        v = (np.asarray(self.velocity(t), dtype=float) if self.velocity
             else (pos(t + h) - pos(t - h)) / (2 * h))
        a = (np.asarray(self.acceleration(t), dtype=float) if self.acceleration
             else (pos(t + h) - 2 * x + pos(t - h)) / h**2)
        return x.ravel(), v.ravel(), a.ravel()
