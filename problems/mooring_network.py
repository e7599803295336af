"""A network of mooring lines joined at points, as MoorPy and MoorDyn describe one: fixed
points (anchors, fairleads) and free connection points (bridle points, clumps, buoys),
and lines of their own line types between them, over a flat seabed at ``z = 0``.

``points`` is a sequence of mappings, each with a ``position`` ``[x, y, z]`` (a fixed
point's place; a free point's start), and optionally ``fixed`` (default False) and
``weight`` (a free point's net weight: weight less buoyancy, negative for a buoy).
``lines`` is a sequence of mappings, each with its ``ends`` ``[i, j]`` (indices into
``points``), ``length`` (unstretched), ``EA``, ``w`` (wet weight per length) and
optionally ``n_points`` and ``CB`` (seabed friction, fully mobilised as MoorPy's; for a
line whose lower end rests on the seabed). A line without ``n_points`` takes
``n_points x length / (the longest line's length)``, at least 2, so that one knob refines
the whole network.

The scene is one string group per line; the lines share the points' nodes, so any number
of elements meet at a point. The nodes are renumbered by reverse Cuthill-McKee
(:func:`scipy.sparse.csgraph.reverse_cuthill_mckee`) so that the free-dof matrices stay
narrow-banded whatever the network's shape. Each line carries its wet weight and its own
seabed (with its friction against the direction from its lower end to its upper end); a
free point carries its net weight.

:meth:`MooringNetwork.exact` is independent of the finite elements: the free points'
positions are the root of their force balances, three per point, where each line's pull
on its ends is the closed-form elastic catenary in its vertical plane
(:func:`~cosserat_strings.problems.mooring_line.elastic_catenary`: with seabed contact
and friction where its lower end rests on the seabed, fully suspended otherwise), solved
by a damped Newton iteration from the given starts. MoorPy's quasi-static ``System``
makes the same model. By default (``start=catenary``) the finite elements start from it, as
mooring codes start their statics from catenaries; their equilibrium does not depend on it
(``start=given`` finds the same, more slowly).
"""
from __future__ import annotations

import math

import attrs
import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..elements.cosserat_string import CosseratString
from ..framework import BodyForce, Fixed, Model, NodalForce
from ..framework.core.errors import ConvergenceError, InputError, SolverError
from ..framework.core.loads import Seabed
from ..framework.core.validation import attrs_validator, boolean, finite_array, integer, one_of, positive, real
from ..framework.meta.problem import Problem, Refinable
from ..materials.laws import Linear
from .mooring_line import (SMOOTHING, _equal_chords, _mappings, elastic_catenary, grounded_length, inextensible_profile,
                           solve_stiff_lines)

POINT_KEYS = ("position", "fixed", "weight")
LINE_KEYS = ("ends", "length", "EA", "w", "n_points", "CB")
#: A point this close to the seabed (relative to the longest line) rests on it.
ON_SEABED = 1e-9


def _point_value(label, key, v):
    if key == "position":
        p = finite_array(label, v, ndim=1)
        if p.size != 3 or p[2] < 0.0:
            raise InputError(label, list(p), "[x, y, z] with z >= 0 (the seabed is z = 0)")
    elif key == "fixed":
        boolean(label, v)
    else:
        real(label, v)


def _line_value(label, key, v):
    if key == "ends":
        if not hasattr(v, "__len__") or len(v) != 2:
            raise InputError(label, v, "two point indices [i, j]")
        for end in v:
            integer(label, end, low=0)
    elif key == "n_points":
        integer(label, v, low=1)
    elif key == "CB":
        real(label, v, low=0.0)
    else:
        positive(label, v)


def _points(name, value):
    """the network's points: mappings with a position [x, y, z] and any of fixed, weight"""
    out = _mappings(name, value, POINT_KEYS, "[{'position': [0, 0, 0], 'fixed': True}, ...]", _point_value)
    return None if out is None else tuple(tuple((k, tuple(v) if k == "position" else v) for k, v in p) for p in out)


def _lines(name, value):
    """the network's lines: mappings with ends [i, j], length, EA, w and any of n_points, CB"""
    out = _mappings(name, value, LINE_KEYS, "[{'ends': [0, 1], 'length': 450, 'EA': 7.5e8, 'w': 200}, ...]",
                    _line_value)
    if out is None:
        return None
    for k, line in enumerate(out):
        missing = [key for key in ("length", "EA", "w") if key not in dict(line)]
        if missing:
            raise InputError(f"{name}[{k}]", dict(line), f"a line with its {', '.join(missing)}")
    return tuple(tuple((key, tuple(v) if key == "ends" else v) for key, v in line) for line in out)


def _bridle_points():
    return ({"position": [0.0, 0.0, 0.0], "fixed": True}, {"position": [370.0, 0.0, 140.0], "weight": 5e3},
            {"position": [400.0, 20.0, 200.0], "fixed": True}, {"position": [400.0, -20.0, 200.0], "fixed": True})


def _bridle_lines():
    return ({"ends": [0, 1], "length": 450.0, "EA": 7.51e8, "w": 200.0},
            {"ends": [1, 2], "length": 60.0, "EA": 3.0e8, "w": 60.0},
            {"ends": [1, 3], "length": 60.0, "EA": 3.0e8, "w": 60.0})


@attrs.frozen
class MooringNetwork(Problem, Refinable):
    """Mooring lines of their own line types joined at fixed and free points, over a flat seabed."""

    name = "mooring-network"
    description = "mooring lines joined at fixed and free points (MoorPy's and MoorDyn's line networks), statics"

    points: tuple = attrs.field(factory=_bridle_points, converter=lambda v: _points("points", v),
                                validator=attrs_validator(_points))
    lines: tuple = attrs.field(factory=_bridle_lines, converter=lambda v: _lines("lines", v),
                               validator=attrs_validator(_lines))
    n_points: int = attrs.field(default=40, validator=attrs_validator(integer, low=2))
    seabed_stiffness: float = attrs.field(default=1e7, validator=attrs_validator(positive))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    start: str = attrs.field(default="catenary", validator=attrs_validator(one_of, options=("catenary", "given")))

    meanings = {
        "points": "fixed and free points: mappings with a position [x, y, z] (a free point's start) and any of "
                  "fixed (default False) and weight (a free point's net weight; negative: a buoy)",
        "lines": "lines between points: mappings with ends [i, j], length, EA, w (wet weight per length) and any "
                 "of n_points and CB (seabed friction of a line resting on the seabed)",
        "n_points": "Cosserat points of the longest line (a line without its own n_points takes its share by "
                    "length, at least 2)",
        "seabed_stiffness": "seabed penalty stiffness relative to w / length (as mooring-line's)",
        "alpha": "director inertia y11 = alpha/12 (no effect on the statics)",
        "start": "catenary: Newton starts with the free points where the lines' closed-form catenaries balance "
                 "(as mooring codes start their statics; the given starts where that fails); given: at the given "
                 "starts. The equilibrium found is the same",
    }

    quantities = ("positions",)

    def __attrs_post_init__(self):
        n = len(self.points)
        used = np.zeros(n, dtype=int)
        for k, line in enumerate(self.line_list()):
            i, j = line["ends"]
            if max(i, j) >= n or i == j:
                raise InputError(f"lines[{k}].ends", [i, j], f"two different points of the {n} given (0 .. {n - 1})")
            a, b = self.point_list()[i]["position"], self.point_list()[j]["position"]
            if np.linalg.norm(b - a) > 1.5 * line["length"] and self.point_list()[i]["fixed"] \
                    and self.point_list()[j]["fixed"]:
                raise InputError(f"lines[{k}].length", line["length"], "a line that reaches between its fixed "
                                 f"ends ({np.linalg.norm(b - a):.6g} apart) without a stretch over 50 %")
            used[[i, j]] += 1
        for i, point in enumerate(self.point_list()):
            if used[i] == 0:
                raise InputError(f"points[{i}]", self.points[i], "a point that some line ends at")
            if point["weight"] and point["fixed"]:
                raise InputError(f"points[{i}].weight", point["weight"], "0 on a fixed point (its support carries it)")
        if all(not p["fixed"] for p in self.point_list()):
            raise InputError("points", "no fixed point", "at least one fixed point (an anchor)")

    # -- the scene ------------------------------------------------------------------------------
    def point_list(self) -> list[dict]:
        """Each point with its defaults filled in (position as an array)."""
        out = []
        for p in self.points:
            p = dict(p)
            out.append({"position": np.asarray(p["position"], dtype=float), "fixed": bool(p.get("fixed", False)),
                        "weight": float(p.get("weight", 0.0))})
        return out

    def line_list(self) -> list[dict]:
        """Each line with its defaults filled in (``n_elems``: its Cosserat points)."""
        raw = [dict(line) for line in self.lines]
        longest = max(line["length"] for line in raw)
        out = []
        for line in raw:
            n = line.get("n_points") or max(2, round(self.n_points * line["length"] / longest))
            out.append({"ends": tuple(int(e) for e in line["ends"]), "length": float(line["length"]),
                        "EA": float(line["EA"]), "w": float(line["w"]), "CB": float(line.get("CB", 0.0)),
                        "n_elems": int(n)})
        return out

    def _layout(self):
        """``(point_node, line_nodes)``: each point's node and each line's nodes from its first end
        to its second, renumbered by reverse Cuthill-McKee."""
        lines = self.line_list()
        n_points = len(self.points)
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

    def _line_start(self, a, b, line):
        """A line's start from point ``a`` to point ``b``: its inextensible catenary in its vertical
        plane (from its lower end; resting on the seabed where it reaches it), nodes at equal
        chords just longer than the elements; shape (n_elems + 1, 3), from ``a``."""
        flip = b[2] < a[2]
        low, high = (b, a) if flip else (a, b)
        span = high[:2] - low[:2]
        h = float(np.hypot(*span))
        e = span / h if h > 0.0 else np.array([1.0, 0.0])
        xs, zs = inextensible_profile(max(h, 1e-9 * line["length"]), high[2] - low[2],
                                      line["length"] * (1.0 + 1e-4), -low[2])
        qx, qz, _ = _equal_chords(xs, zs, line["n_elems"])
        pts = np.empty((line["n_elems"] + 1, 3))
        pts[:, :2] = low[:2] + np.outer(qx, e)
        pts[:, 2] = low[2] + qz
        pts[0], pts[-1] = low, high
        return pts[::-1] if flip else pts

    def build(self) -> Model:
        """One string group per line, sharing the points' nodes; the fixed points held; each
        line's wet weight and seabed; each free point's net weight. Each line starts on its
        inextensible catenary between its ends' starts (:attr:`start`)."""
        points, lines = self.point_list(), self.line_list()
        if self.start == "catenary":
            try:
                for point, position in zip(points, self.exact()["positions"]):
                    point["position"] = np.asarray(position)
            except SolverError:
                pass  # the given starts
        point_node, line_nodes = self._layout()
        n_nodes = int(max(nodes.max() for nodes in line_nodes)) + 1
        X = np.zeros((n_nodes, 3))
        start = np.zeros((n_nodes, 3))
        xi = np.zeros(n_nodes)
        groups, loads = [], []
        law = Linear()
        for k, (line, nodes) in enumerate(zip(lines, line_nodes)):
            a, b = (points[e]["position"] for e in line["ends"])
            X[nodes] = a + np.outer(np.linspace(0.0, 1.0, nodes.size), b - a)
            start[nodes] = self._line_start(a, b, line)
            xi[nodes[1:-1]] = line["length"] * np.arange(1, nodes.size - 1) / (nodes.size - 1)
            n = line["n_elems"]
            groups.append(CosseratString(np.stack([nodes[:-1], nodes[1:]], axis=1), P=line["EA"], rho0=line["w"] / 9.81,
                                         alpha=self.alpha, material=law, D=line["length"] / n))
            low, high = (b, a) if b[2] < a[2] else (a, b)
            direction = np.append(high[:2] - low[:2], 0.0)
            if np.linalg.norm(direction) == 0.0:
                direction = np.array([1.0, 0.0, 0.0])
            stiffness = self.seabed_stiffness * line["w"] / line["length"]
            smooth = SMOOTHING * line["w"] / stiffness
            loads += [BodyForce([0.0, 0.0, -line["w"]], groups=[k]),
                      Seabed(z=Seabed.resting_depth(stiffness, smooth, line["w"]), stiffness=stiffness,
                             friction=line["CB"], direction=direction, smoothing=smooth, level=0.0, groups=[k])]
        for i, point in enumerate(points):
            start[point_node[i]] = X[point_node[i]] = point["position"]
            if point["weight"]:
                loads.append(NodalForce([int(point_node[i])], [0.0, 0.0, -point["weight"]]))
        fixed = [int(point_node[i]) for i, p in enumerate(points) if p["fixed"]]
        return Model(X, groups, constraints=[Fixed(fixed)], loads=loads, x0=start, xi=xi)

    # -- solving --------------------------------------------------------------------------------
    def solve(self, model=None, callbacks=()):
        """Newton from the given starts, through :func:`~.mooring_line.solve_stiff_lines` (the
        lines softened first where they are stiff against their weight)."""
        model = self.build() if model is None else model
        lines = self.line_list()
        weight = sum(line["w"] * line["length"] for line in lines)
        return solve_stiff_lines(model, lambda: model.x0, weight, max(line["EA"] for line in lines), callbacks)

    # -- results --------------------------------------------------------------------------------
    def summary(self, result) -> dict:
        model, x = result.model, result.x
        cf = result.contact_forces
        point_node, _ = self._layout()
        asm = model.assembler()
        pull = (asm.external_force(x, 0.0) - asm.internal_force(x)).reshape(x.shape)  # the lines on their supports
        seabeds = [ld for ld in model.loads if isinstance(ld, Seabed)]
        lines = self.line_list()
        return {
            "positions": [x[n].tolist() for n in point_node],
            "end_tensions": [[float(np.linalg.norm(cf[k][0, 0])), float(np.linalg.norm(cf[k][-1, 1]))]
                             for k in range(len(lines))],
            "LBot": [grounded_length(model, x, [seabeds[k]], [model.groups[k]], [line["w"]])[0]
                     for k, line in enumerate(lines)],
            "fixed_forces": [(-pull[n]).tolist() if p["fixed"] else None
                             for n, p in zip(point_node, self.point_list())],
            "seabed_reaction": grounded_length(model, x, seabeds, [], [])[1],
        }

    def line_forces(self, a, b, line):
        """The closed-form elastic catenary of ``line`` from point ``a`` to ``b`` (positions), in
        its vertical plane: the forces it exerts on ``a`` and on ``b``, the tensions at its ends
        (``a``, ``b``) and its grounded length. Its lower end rests on the seabed (friction ``CB``)
        or hangs free above it (the line then must not reach the seabed)."""
        flip = b[2] < a[2]
        low, high = (b, a) if flip else (a, b)
        span = high[:2] - low[:2]
        h = float(np.hypot(*span))
        if h <= 1e-12 * line["length"]:
            raise ConvergenceError("a vertical line: not covered by the closed-form catenary")
        e = np.append(span / h, 0.0)
        on_seabed = low[2] <= ON_SEABED * line["length"]
        sol = elastic_catenary(h, high[2] - low[2], line["length"], line["EA"], line["w"],
                               line["CB"] if on_seabed else -low[2])
        on_low = sol.HA * e + np.array([0.0, 0.0, sol.VA])
        on_high = -sol.H * e - np.array([0.0, 0.0, sol.VF])
        T_low, T_high = float(math.hypot(sol.HA, sol.VA)), float(math.hypot(sol.H, sol.VF))
        if flip:
            return on_high, on_low, (T_high, T_low), sol.LB
        return on_low, on_high, (T_low, T_high), sol.LB

    def exact(self) -> dict:
        """The free points where every line's closed-form pull and the points' weights balance
        (see the module docstring), the lines' end tensions and grounded lengths there."""
        points, lines = self.point_list(), self.line_list()
        free = [i for i, p in enumerate(points) if not p["fixed"]]
        scale = sum(line["w"] * line["length"] for line in lines) + sum(abs(p["weight"]) for p in points)

        def placed(q):
            pos = [p["position"].copy() for p in points]
            for k, i in enumerate(free):
                pos[i] = np.asarray(q[3 * k:3 * k + 3], dtype=float)
            return pos

        def balance(q):
            """The free points' net forces over the weights' scale; None where a line has no
            closed form (it would reach the seabed from a raised end, or stand vertical)."""
            pos = placed(q)
            net = {i: np.array([0.0, 0.0, -points[i]["weight"]]) for i in free}
            try:
                for line in lines:
                    i, j = line["ends"]
                    on_i, on_j, _, _ = self.line_forces(pos[i], pos[j], line)
                    if i in net:
                        net[i] += on_i
                    if j in net:
                        net[j] += on_j
            except (ConvergenceError, ValueError, ZeroDivisionError, OverflowError):
                return None
            return np.concatenate([net[i] for i in free]) / scale

        q = np.concatenate([points[i]["position"] for i in free]) if free else np.zeros(0)
        if free:
            longest = max(line["length"] for line in lines)
            q = _damped_newton(balance, q, 1e-7 * longest)
            if q is None:
                raise SolverError("the free points' balance of closed-form catenaries did not solve from the given "
                                  "starts")
        pos = placed(q)
        tensions, grounded = [], []
        for line in lines:
            _, _, T, LB = self.line_forces(pos[line["ends"][0]], pos[line["ends"][1]], line)
            tensions.append(list(T))
            grounded.append(LB)
        return {"positions": [p.tolist() for p in pos], "end_tensions": tensions, "LBot": grounded}

    def errors(self, summary, exact, reduced):
        if not exact:
            return {}
        longest = max(line["length"] for line in self.line_list())
        free = [i for i, p in enumerate(self.point_list()) if not p["fixed"]]
        position = max((float(np.linalg.norm(np.subtract(summary["positions"][i], exact["positions"][i])))
                        for i in free), default=0.0) / longest
        tension = max(abs(a - b) / b for s, e in zip(summary["end_tensions"], exact["end_tensions"])
                      for a, b in zip(s, e))
        return {"positions": position, "end_tensions": tension,
                "LBot": max(abs(a - b) for a, b in zip(summary["LBot"], exact["LBot"])) / longest}

    def difference(self, a, b) -> float:
        longest = max(line["length"] for line in self.line_list())
        return float(np.max(np.abs(np.subtract(a, b)))) / longest


def _damped_newton(fun, x, h, tol=1e-12, max_iter=200):
    """A root of ``fun`` from ``x``: Newton with a forward-difference Jacobian (step ``h``)
    and a backtracking line search on ``|fun|`` that also backs off where ``fun`` is None
    (undefined); None if it stalls."""
    r = fun(x)
    if r is None:
        return None
    for _ in range(max_iter):
        if np.max(np.abs(r)) < tol:
            return x
        J = np.empty((r.size, x.size))
        for k in range(x.size):
            step = np.zeros_like(x)
            step[k] = h
            rk = fun(x + step)
            if rk is None:
                step[k] = -h
                rk = fun(x + step)
                if rk is None:
                    return None
            J[:, k] = (rk - r) / step[k]
        try:
            dx = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            return None
        lam, norm = 1.0, float(np.linalg.norm(r))
        while lam > 1e-8:
            trial = fun(x + lam * dx)
            if trial is not None and np.linalg.norm(trial) <= (1.0 - 1e-4 * lam) * norm:
                x, r = x + lam * dx, trial
                break
            lam *= 0.5
        else:
            return None
    return x if np.max(np.abs(r)) < tol else None
