"""Networks of mooring lines joined at points: the node layout, each line's start and plane, and
the closed-form balance of the free points.

A network is a list of points (mappings with a ``position``, ``fixed`` and a net ``weight``)
and of lines (mappings with their ``ends`` ``[i, j]``, ``length``, ``EA``, ``w``, ``CB`` and
``n_elems``), as :mod:`~cosserat_strings.problems.water.line_types` checks them.
:func:`closed_form_balance` places the free points where every line's closed-form elastic
catenary (:func:`~cosserat_strings.problems.water.catenaries.elastic_catenary`) and the
points' weights balance: independent of the finite elements, MoorPy's quasi-static model.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ...framework.core.errors import ConvergenceError, DomainError, SolverError
from ...framework.solvers.newton import NewtonOptions, newton
from .catenaries import elastic_catenary, equal_chords, inextensible_profile

#: A point this close to the seabed (relative to the longest line) rests on it.
ON_SEABED = 1e-9


def layout(n_points: int, lines) -> tuple[np.ndarray, list[np.ndarray]]:
    """``(point_node, line_nodes)``: each point's node and each line's nodes from its first end
    to its second (the points first, then each line's inner nodes), renumbered by reverse
    Cuthill-McKee (:func:`scipy.sparse.csgraph.reverse_cuthill_mckee`) so that the free-dof
    matrices stay narrow-banded whatever the network's shape."""
    line_nodes, count = [], n_points
    for line in lines:
        inner = np.arange(count, count + line["n_elems"] - 1)
        count += inner.size
        line_nodes.append(np.concatenate([[line["ends"][0]], inner, [line["ends"][1]]]))
    conn = np.concatenate([np.stack([nodes[:-1], nodes[1:]], axis=1) for nodes in line_nodes])
    graph = scipy.sparse.coo_matrix((np.ones(len(conn)), (conn[:, 0], conn[:, 1])), shape=(count, count)).tocsr()
    order = reverse_cuthill_mckee(graph + graph.T, symmetric_mode=True)
    new = np.empty(count, dtype=int)
    new[order] = np.arange(count)
    return new[:n_points], [new[nodes] for nodes in line_nodes]


def vertical_plane(a, b):
    """A line's vertical plane between points ``a`` and ``b``: whether ``b`` is the lower end,
    the lower and the upper end, their horizontal distance ``h`` and the unit horizontal
    direction from the lower to the upper (3-vector; ``+x`` for a vertical line)."""
    flip = b[2] < a[2]
    low, high = (b, a) if flip else (a, b)
    span = high[:2] - low[:2]
    h = float(np.hypot(*span))
    e = np.append(span / h, 0.0) if h > 0.0 else np.array([1.0, 0.0, 0.0])
    return flip, low, high, h, e


def line_start(a, b, line):
    """A line's start from point ``a`` to point ``b``: its inextensible catenary in its vertical
    plane (from its lower end; resting on the seabed where it reaches it), nodes at equal
    chords just longer than the elements; shape (n_elems + 1, 3), from ``a``."""
    flip, low, high, h, e = vertical_plane(a, b)
    xs, zs = inextensible_profile(max(h, 1e-9 * line["length"]), high[2] - low[2],
                                  line["length"] * (1.0 + 1e-4), -low[2])
    qx, qz, _ = equal_chords(xs, zs, line["n_elems"])
    pts = np.empty((line["n_elems"] + 1, 3))
    pts[:, :2] = low[:2] + np.outer(qx, e[:2])
    pts[:, 2] = low[2] + qz
    pts[0], pts[-1] = low, high
    return pts[::-1] if flip else pts


def catenary_pull(a, b, line):
    """The closed-form elastic catenary of ``line`` from point ``a`` to ``b`` (positions), in
    its vertical plane: the forces it exerts on ``a`` and on ``b``, the tensions at its ends
    (``a``, ``b``) and its grounded length. Its lower end rests on the seabed (friction ``CB``)
    or hangs free above it (the line then must not reach the seabed)."""
    flip, low, high, h, e = vertical_plane(a, b)
    if h <= 1e-12 * line["length"]:
        raise ConvergenceError("a vertical line: not covered by the closed-form catenary")
    on_seabed = low[2] <= ON_SEABED * line["length"]
    sol = elastic_catenary(h, high[2] - low[2], line["length"], line["EA"], line["w"],
                           line["CB"] if on_seabed else -low[2])
    on_low = sol.HA * e + np.array([0.0, 0.0, sol.VA])
    on_high = -sol.H * e - np.array([0.0, 0.0, sol.VF])
    T_low, T_high = float(math.hypot(sol.HA, sol.VA)), float(math.hypot(sol.H, sol.VF))
    if flip:
        return on_high, on_low, (T_high, T_low), sol.LB
    return on_low, on_high, (T_low, T_high), sol.LB


def closed_form_balance(points, lines) -> dict:
    """The free points where every line's closed-form pull and the points' weights balance, and
    the lines' end tensions and grounded lengths there: ``{"positions", "end_tensions", "LBot"}``.

    The free points' net forces over the weights' scale are solved by the framework's Newton
    (:func:`~cosserat_strings.framework.solvers.newton.newton`) with a forward-difference
    Jacobian, from the given positions; a state where a line has no closed form (it would reach
    the seabed from a raised end, or stand vertical) is outside the domain, and the line search
    backs off from it. Raises :class:`SolverError` where it does not solve."""
    free = [i for i, p in enumerate(points) if not p["fixed"]]
    scale = sum(line["w"] * line["length"] for line in lines) + sum(abs(p["weight"]) for p in points)

    def placed(q):
        pos = [p["position"].copy() for p in points]
        for k, i in enumerate(free):
            pos[i] = np.asarray(q[3 * k:3 * k + 3], dtype=float)
        return pos

    def balance(q):
        pos = placed(q)
        net = {i: np.array([0.0, 0.0, -points[i]["weight"]]) for i in free}
        try:
            for line in lines:
                i, j = line["ends"]
                on_i, on_j, _, _ = catenary_pull(pos[i], pos[j], line)
                if i in net:
                    net[i] += on_i
                if j in net:
                    net[j] += on_j
        except (ConvergenceError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise DomainError(f"no closed-form catenary here: {exc}") from None
        return np.concatenate([net[i] for i in free]) / scale

    q = np.concatenate([points[i]["position"] for i in free]) if free else np.zeros(0)
    if free:
        h = 1e-7 * max(line["length"] for line in lines)

        def jacobian(x):
            r = balance(x)
            J = np.empty((r.size, x.size))
            for k in range(x.size):
                step = np.zeros_like(x)
                step[k] = h
                try:
                    rk = balance(x + step)
                except DomainError:
                    step[k] = -h
                    rk = balance(x + step)
                J[:, k] = (rk - r) / step[k]
            return J

        try:
            res = newton(balance, jacobian, q, NewtonOptions(rtol=1e-12, xtol=0.0, max_iter=200, max_backtracks=27))
        except DomainError:
            res = None
        if res is None or not res.converged:
            raise SolverError("the free points' balance of closed-form catenaries did not solve from the given "
                              "starts (not covered by the closed form: a free point resting on the seabed, a "
                              "line reaching the seabed from a raised end, a vertical line)")
        q = res.x
    pos = placed(q)
    tensions, grounded = [], []
    for line in lines:
        _, _, T, LB = catenary_pull(pos[line["ends"][0]], pos[line["ends"][1]], line)
        tensions.append(list(T))
        grounded.append(LB)
    return {"positions": [p.tolist() for p in pos], "end_tensions": tensions, "LBot": grounded}
