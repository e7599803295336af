"""Lines that break: MoorDyn-F's failures, the network after them, and the event that breaks them.

A failure releases some lines from one point, at a time or when the tension of one of them
there first reaches a breaking load, whichever comes first, as MoorDyn-F's ``FAILURE``
section gives them (``FailureID Point Line(s) FailTime FailTen``, 0 for a trigger not set).
The lines it releases stay joined to each other at a new free point in the place of the old
one, carrying nothing but their own ends. A point left without a line (a fairlead whose one
line broke) leaves the scene: nothing holds it any more.

The tension that breaks a line is that of its end segment at the point, ``P g*(a)`` of its
law (MoorDyn's segment tension less its damping part).
"""
from __future__ import annotations

import numpy as np

from ...framework.core.errors import InputError
from ...framework.core.validation import integer, real
from .line_types import checked_mappings

FAILURE_KEYS = ("point", "lines", "time", "tension")


def _failure_value(label, key, v):
    if key == "point":
        integer(label, v, low=0)
    elif key == "lines":
        if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) == 0:
            raise InputError(label, v, "a list of line indices [k, ...] (at least one)")
        for k in v:
            integer(label, k, low=0)
    elif v is not None:
        real(label, v, low=0.0)


def checked_failures(name, value):
    """line failures: mappings with a point, the lines it releases, and a time (s) or a tension
    (N) that breaks them (0 or None: not that trigger), as MoorDyn-F's FAILURE rows"""
    out = checked_mappings(name, value, FAILURE_KEYS, "[{'point': 2, 'lines': [1], 'time': 30}, ...]",
                           _failure_value)
    if out is None:
        return ()
    failures = []
    for k, row in enumerate(out):
        f = dict(row)
        if "point" not in f or "lines" not in f:
            raise InputError(f"{name}[{k}]", f, "a failure with its point and its lines")
        time, tension = float(f.get("time") or 0.0), float(f.get("tension") or 0.0)
        if time == 0.0 and tension == 0.0:
            raise InputError(f"{name}[{k}]", f, "a failure with a time > 0 or a tension > 0 (what breaks it)")
        failures.append((("point", int(f["point"])), ("lines", tuple(int(i) for i in f["lines"])),
                         ("time", time), ("tension", tension)))
    return tuple(failures)


def check_against(failures, points, lines, name="failures"):
    """Refuse failures that do not fit the network: a line that does not end at the failure's
    point, a line released twice from one point, or every line of a free point released."""
    seen = set()
    for k, f in enumerate(failures):
        f = dict(f)
        p = f["point"]
        if p >= len(points):
            raise InputError(f"{name}[{k}].point", p, f"a point of the {len(points)} given (0 .. {len(points) - 1})")
        for i in f["lines"]:
            if i >= len(lines) or p not in lines[i]["ends"]:
                ends = [j for j, ln in enumerate(lines) if p in ln["ends"]]
                raise InputError(f"{name}[{k}].lines", list(f["lines"]),
                                 f"lines that end at point {p} (these do: {ends})")
            if (p, i) in seen:
                raise InputError(f"{name}[{k}].lines", list(f["lines"]), f"a line that no other failure releases "
                                 f"from point {p} (line {i} is released there twice)")
            seen.add((p, i))
        left = [j for j, ln in enumerate(lines) if p in ln["ends"] and (p, j) not in seen]
        pt = points[p]
        if not left and not pt["fixed"]:
            raise InputError(f"{name}[{k}].lines", list(f["lines"]), f"not every line of the free point {p}: "
                             "released together, they would only join again at a new free point there")


def network_after(points, lines, failures):
    """``(points, lines, kept)`` of the network after ``failures`` (the checked mappings, in the
    order they happened): each failure's lines moved from its point to a new free point there
    (appended), and every point left with no line dropped; ``kept[i]``: the new index of
    point ``i`` (the given ones, then the failures' new points), -1 where it was dropped."""
    points = [dict(p) for p in points]
    lines = [dict(ln) for ln in lines]
    for f in failures:
        f = dict(f)
        p, q = f["point"], len(points)
        points.append({**points[p], "position": np.array(points[p]["position"], dtype=float), "fixed": False,
                       "vessel": False, "weight": 0.0, "mass": 0.0, "volume": 0.0, "CdA": 0.0, "Ca": 0.0})
        for i in f["lines"]:
            ends = list(lines[i]["ends"])
            ends[ends.index(p)] = q
            lines[i]["ends"] = tuple(ends)
    used = np.zeros(len(points), dtype=bool)
    for ln in lines:
        used[list(ln["ends"])] = True
    kept = np.where(used, np.cumsum(used) - 1, -1)
    for ln in lines:
        ln["ends"] = tuple(int(kept[e]) for e in ln["ends"])
    return [p for p, u in zip(points, used) if u], lines, kept


def node_source(before, after):
    """For each node of the network after a failure, the node of the network before it whose
    state it takes: ``before``/``after`` the layouts ``(point_node, line_nodes)``. Every node
    is a node of some line (a point without a line has left the scene), each line's nodes in
    the same order in both: a released end takes its old point's state."""
    lines_b, lines_a = before[1], after[1]
    source = np.full(int(max(nodes.max() for nodes in lines_a)) + 1, -1, dtype=np.intp)
    for nodes_b, nodes_a in zip(lines_b, lines_a):
        source[nodes_a] = nodes_b
    return source


class LineFailure:
    """One failure as an event of the run (:mod:`~cosserat_strings.framework.solvers.events`):
    due at its ``time``, or watched every step where it has a breaking ``tension``.

    ``ends``: for each line it releases, ``(group, element)`` of its end segment at the point;
    ``rebuild(applied)``: the model and the layout ``(point_node, line_nodes)`` of the network
    after the failures of indices ``applied`` (``rebuild(applied, build=False)``: the layout alone)."""

    def __init__(self, index, failure, ends, rebuild):
        f = dict(failure)
        self.index, self.point, self.lines = index, f["point"], tuple(f["lines"])
        self.time = f["time"] or None
        self.breaking = f["tension"]
        self.watches = self.breaking > 0.0
        self.ends, self.rebuild = tuple(ends), rebuild

    def tension(self, model, x) -> float:
        """The largest of the released lines' end-segment tensions at the point."""
        return max(float(model.groups[g].tension(x)[e]) for g, e in self.ends)

    def check(self, model, t, state):
        T = self.tension(model, state.x)
        by_tension = self.watches and T >= self.breaking
        if not (by_tension or (self.time is not None and t + 1e-9 * max(1.0, self.time) >= self.time)):
            return None
        return {"failure": self.index, "point": self.point, "lines": list(self.lines),
                "cause": "tension" if by_tension else "time", "tension": T}

    def apply(self, model, state, before):
        applied = [r["failure"] for r in before]
        after, layout = self.rebuild(applied + [self.index])
        return after, node_source(self.rebuild(applied, build=False), layout)
