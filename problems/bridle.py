"""A bridle: a mooring line from an anchor on the seabed up to a free bridle point, where two
legs split off to two fairleads.

The anchor is at the origin on a flat seabed (``z = 0``); the fairleads are at
``(x, +-spread/2, z)``. The main line (``length``, ``EA``, wet weight ``w``, seabed friction
``CB``) rises from the anchor, partly grounded, to the bridle point; from there the two
legs (``leg_length``, ``leg_EA``, ``leg_w``) hang to the fairleads. A point body of net
weight ``bridle_weight`` may sit at the bridle point (a shackle plate, a clump; negative
for a buoy). The inputs follow MoorPy's ``catenary()`` (a wet weight per length, EA,
CB); the bridle point is free, so the statics is a small line network: three elements
meet at its node.

The scene is two string groups, the main line and the two legs, sharing the bridle point's
node. The main line is numbered from the anchor to the bridle point; the legs then level by
level from the bridle point outwards, the two legs' nodes interleaved, so that every element
joins nodes at most two apart and the free-dof matrices stay banded.

:meth:`MooringBridle.exact` is independent of the finite elements: the bridle point
``(x_P, 0, z_P)`` (on the symmetry plane) is the root of its two force balances, horizontal
and vertical, where each line's pull on it is the closed-form elastic catenary
(:func:`~cosserat_strings.problems.water.catenaries.elastic_catenary`): the main line with its
seabed contact and friction, each leg fully suspended.
"""
from __future__ import annotations

import math

import attrs
import numpy as np
import scipy.optimize

from ..elements.cosserat_string import CosseratString
from ..framework import BodyForce, Fixed, Model, NodalForce, StaticSolver
from ..framework.core.errors import ConvergenceError, InputError, SolverError
from ..framework.core.validation import attrs_validator, integer, positive, real
from ..framework.meta.problem import Problem, Refinable
from ..materials.laws import Linear
from .water.catenaries import (elastic_catenary, equal_chords, inextensible_profile, segmented_catenary,
                               segmented_profile)
from .water.scene import grounded_length, static_seabed
from .water.seabed import Seabed


@attrs.frozen
class MooringBridle(Problem, Refinable):
    """A mooring line from the anchor to a free bridle point, two legs from there to two fairleads."""

    name = "mooring-bridle"
    description = "a mooring line split at a free bridle point into two legs to two fairleads (a line network)"
    #: The unit of each result key (SI).
    units = {"LBot": "m", "bridle_x": "m", "bridle_y": "m", "bridle_z": "m", "fAH": "N", "fAV": "N",
             "fairlead_force": "N", "fairlead_tension": "N", "main_tension": "N", "seabed_reaction": "N"}

    x: float = attrs.field(default=400.0, validator=attrs_validator(positive))
    z: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    spread: float = attrs.field(default=40.0, validator=attrs_validator(positive))
    length: float = attrs.field(default=450.0, validator=attrs_validator(positive))
    EA: float = attrs.field(default=7.51e8, validator=attrs_validator(positive))
    w: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    CB: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    leg_length: float = attrs.field(default=60.0, validator=attrs_validator(positive))
    leg_EA: float = attrs.field(default=3.0e8, validator=attrs_validator(positive))
    leg_w: float = attrs.field(default=60.0, validator=attrs_validator(positive))
    bridle_weight: float = attrs.field(default=0.0, validator=attrs_validator(real))
    n_points: int = attrs.field(default=40, validator=attrs_validator(integer, low=2))
    leg_points: int | None = attrs.field(default=None,
                                         validator=attrs.validators.optional(attrs_validator(integer, low=1)))
    seabed_stiffness: float = attrs.field(default=1e7, validator=attrs_validator(positive))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))

    meanings = {
        "x": "horizontal distance from the anchor to the fairleads (along +x)",
        "z": "height of the fairleads above the anchor (on the seabed)",
        "spread": "distance between the two fairleads (along y)",
        "length": "unstretched length of the main line (anchor to bridle point)",
        "EA": "axial stiffness of the main line (a force)",
        "w": "wet weight per unit length of the main line",
        "CB": "seabed friction coefficient of the main line (fully mobilised, MoorPy's)",
        "leg_length": "unstretched length of each bridle leg",
        "leg_EA": "axial stiffness of the legs",
        "leg_w": "wet weight per unit length of the legs",
        "bridle_weight": "net weight of a point body at the bridle point (negative: a buoy)",
        "n_points": "Cosserat points of the main line",
        "leg_points": "Cosserat points of each leg; None: n_points leg_length / length (at least 2)",
        "seabed_stiffness": "seabed penalty stiffness relative to w / length (as mooring-line's)",
        "alpha": "director inertia y11 = alpha/12 (no effect on the statics)",
    }

    quantities = ("bridle_x", "bridle_z")

    def __attrs_post_init__(self):
        if self.spread >= 2.0 * self.leg_length:
            raise InputError("spread", self.spread, f"fairleads closer than two leg lengths ({2 * self.leg_length:g})")
        reach = math.hypot(self.x, self.z)
        if reach > 1.5 * (self.length + self.leg_length):
            raise InputError("length", self.length, f"a main line and legs that reach the fairleads ({reach:.6g} "
                             "away) without a stretch over 50 %")
        if self.bridle_weight < -(self.w * self.length + 2.0 * self.leg_w * self.leg_length):
            raise InputError("bridle_weight", self.bridle_weight, "a buoyancy the lines' weight can hold down")

    # -- the scene ------------------------------------------------------------------------------
    def legs(self) -> int:
        """Cosserat points of each leg."""
        if self.leg_points is not None:
            return self.leg_points
        return max(2, round(self.n_points * self.leg_length / self.length))

    @property
    def bridle(self) -> int:
        """The bridle point's node (the main line's last)."""
        return self.n_points

    def node(self, leg: int, j) -> np.ndarray:
        """The node ``j`` elements from the bridle point along leg ``leg`` (0: +y, 1: -y)."""
        j = np.asarray(j)
        return np.where(j == 0, self.n_points, self.n_points + 1 + 2 * (j - 1) + leg)

    def fairleads(self) -> list[int]:
        return [int(self.node(k, self.legs())) for k in range(2)]

    def fairlead_positions(self) -> np.ndarray:
        return np.array([[self.x, 0.5 * self.spread, self.z], [self.x, -0.5 * self.spread, self.z]])

    def _groups(self):
        N, M = self.n_points, self.legs()
        main = np.stack([np.arange(N), np.arange(1, N + 1)], axis=1)
        j = np.arange(M)
        legs = np.concatenate([np.stack([self.node(k, j), self.node(k, j + 1)], axis=1) for k in range(2)])
        law = Linear()
        return [CosseratString(main, P=self.EA, rho0=self.w / 9.81, alpha=self.alpha, material=law,
                               D=self.length / N),
                CosseratString(legs, P=self.leg_EA, rho0=self.leg_w / 9.81, alpha=self.alpha, material=law,
                               D=self.leg_length / M)]

    def arc_lengths(self) -> np.ndarray:
        """Each node's unstretched arc length from the anchor (along the main line, then a leg)."""
        N, M = self.n_points, self.legs()
        xi = np.empty(N + 1 + 2 * M)
        xi[:N + 1] = np.arange(N + 1) * self.length / N
        for k in range(2):
            xi[self.node(k, np.arange(1, M + 1))] = self.length + np.arange(1, M + 1) * self.leg_length / M
        return xi

    def build(self) -> Model:
        """The main line and the legs, the anchor and the fairleads fixed, the wet weights, the
        seabed (with friction under the main line) and the bridle point's weight."""
        N, M = self.n_points, self.legs()
        X = np.zeros((N + 1 + 2 * M, 3))
        X[:N + 1, 0] = np.linspace(0.0, self.x, N + 1)
        X[:N + 1, 2] = np.linspace(0.0, self.z, N + 1)
        for k, F in enumerate(self.fairlead_positions()):
            X[self.node(k, np.arange(1, M + 1))] = X[N] + np.outer(np.arange(1, M + 1) / M, F - X[N])
        loads = [BodyForce([0.0, 0.0, -self.w], groups=[0]), BodyForce([0.0, 0.0, -self.leg_w], groups=[1]),
                 static_seabed(self.w, self.length, self.seabed_stiffness, (self.CB, (1.0, 0.0, 0.0)), groups=[0]),
                 static_seabed(self.leg_w, self.leg_length, self.seabed_stiffness, (0.0, (1.0, 0.0, 0.0)), groups=[1])]
        if self.bridle_weight:
            loads.append(NodalForce([self.bridle], [0.0, 0.0, -self.bridle_weight]))
        return Model(X, self._groups(), constraints=[Fixed([0] + self.fairleads())], loads=loads,
                     x0=self.guess(), xi=self.arc_lengths())

    def _plane_guess(self):
        """The bridle point's start ``(x_P, z_P)`` and the main line's nodes: the segmented
        catenary, in the legs' plane of symmetry, of the main line followed by the two legs
        folded into one segment of their weight (their extent in that plane, straight), each
        at least 1e-4 stretched, with the bridle point's weight at the joint."""
        half = 0.5 * self.spread
        extent = math.sqrt(self.leg_length**2 - half**2)
        total = self.w * self.length + 2.0 * self.leg_w * self.leg_length
        soft = [(self.length, min(self.EA, total * 1e4), self.w),
                (extent, min(self.leg_EA, total * 1e4), 2.0 * self.leg_w * self.leg_length / extent)]
        s = np.arange(self.n_points + 1) * self.length / self.n_points
        try:
            H, _, VA, LB = segmented_catenary(self.x, self.z, soft, 0.0, [self.bridle_weight])
            px, pz = segmented_profile(soft, H, VA, LB, s, [self.bridle_weight])
        except ConvergenceError:  # the inextensible catenary of the folded line
            xs, zs = inextensible_profile(self.x, self.z, (self.length + extent) * (1.0 + 1e-4), 0.0)
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(zs)))])
            px, pz = np.interp(s * arc[-1] / (self.length + extent), arc, xs), \
                np.interp(s * arc[-1] / (self.length + extent), arc, zs)
        return px, np.maximum(pz, 0.0)

    def guess(self) -> np.ndarray:
        """The start of Newton: the main line on :meth:`_plane_guess`, each leg on its
        inextensible catenary from there to its fairlead (in its own vertical plane), nodes at
        equal chords just longer than the elements, so that every element starts in tension."""
        px, pz = self._plane_guess()
        N, M = self.n_points, self.legs()
        x = np.zeros((N + 1 + 2 * M, 3))
        x[:N + 1, 0], x[:N + 1, 2] = px, pz
        P = x[N]
        for k, F in enumerate(self.fairlead_positions()):
            span = F[:2] - P[:2]
            h = float(np.hypot(*span))
            xs, zs = inextensible_profile(h, F[2] - P[2], self.leg_length * (1.0 + 1e-4), -P[2])
            qx, qz, _ = equal_chords(xs, zs, M)
            nodes = self.node(k, np.arange(M + 1))
            x[nodes, :2] = P[:2] + np.outer(qx / h, span)
            x[nodes, 2] = P[2] + qz
        return x

    # -- solving --------------------------------------------------------------------------------
    def solve(self, model=None, callbacks=()):
        model = self.build() if model is None else model
        return StaticSolver(model).solve(callbacks)

    # -- results --------------------------------------------------------------------------------
    def summary(self, result) -> dict:
        model, x = result.model, result.x
        cf = result.contact_forces
        N, M = self.n_points, self.legs()
        asm = model.assembler()
        pull = (asm.external_force(x, 0.0) - asm.internal_force(x)).reshape(x.shape)  # the lines on their supports
        fA = -pull[0]
        seabeds = [ld for ld in model.loads if isinstance(ld, Seabed)]  # the main line's first
        points = [(N, self.bridle_weight)] if self.bridle_weight else []
        grounded, _ = grounded_length(model, x, seabeds[:1], [model.groups[0]], [self.w], points)
        return {
            "bridle_x": float(x[N, 0]), "bridle_y": float(x[N, 1]), "bridle_z": float(x[N, 2]),
            "fairlead_tension": [float(np.linalg.norm(cf[1][(k + 1) * M - 1, 1])) for k in range(2)],
            "main_tension": float(np.linalg.norm(cf[0][-1, 1])),
            "fAH": float(-fA[0]), "fAV": float(-fA[2]),
            "LBot": grounded,
            "seabed_reaction": grounded_length(model, x, seabeds, [], [])[1],
            "fairlead_force": [(-pull[n]).tolist() for n in self.fairleads()],
        }

    def _lines(self, xp, zp):
        """The closed-form catenaries through a bridle point at ``(xp, 0, zp)``: the main line's
        and one leg's (the other is its mirror image), and the leg's horizontal span."""
        main = elastic_catenary(xp, zp, self.length, self.EA, self.w, self.CB)
        h = math.hypot(self.x - xp, 0.5 * self.spread)
        leg = elastic_catenary(h, self.z - zp, self.leg_length, self.leg_EA, self.leg_w, -zp)
        return main, leg, h

    def exact(self) -> dict:
        """The bridle point's equilibrium between the closed-form catenaries (see the module
        docstring): ``-H_main + 2 H_leg (x - x_P) / h = 0`` and ``-V_main + 2 V_leg,P - W = 0``
        (``V_main`` the main line's vertical pull down at its top, ``V_leg,P`` a leg's vertical
        pull at its lower end, ``W`` the point's net weight), solved for ``(x_P, z_P)`` by
        :func:`scipy.optimize.root` from the folded line's point (:meth:`_plane_guess`)."""
        scale = self.w * self.length + 2.0 * self.leg_w * self.leg_length + abs(self.bridle_weight)

        def balance(p):
            try:
                main, leg, h = self._lines(*p)
            except (ConvergenceError, ValueError, ZeroDivisionError, OverflowError):
                return np.full(2, 1e3)
            return np.array([-main.H + 2.0 * leg.H * (self.x - p[0]) / h,
                             -main.VF + 2.0 * leg.VA - self.bridle_weight]) / scale

        px, pz = self._plane_guess()
        sol = scipy.optimize.root(balance, [px[-1], pz[-1]], method="hybr", tol=1e-14)
        if not (np.all(np.isfinite(sol.x)) and np.max(np.abs(balance(sol.x))) < 1e-10):
            raise SolverError("the bridle point's balance of closed-form catenaries did not solve")
        xp, zp = (float(v) for v in sol.x)
        main, leg, _ = self._lines(xp, zp)
        T = float(math.hypot(leg.H, leg.VF))
        return {"bridle_x": xp, "bridle_y": 0.0, "bridle_z": zp, "fairlead_tension": [T, T],
                "main_tension": float(math.hypot(main.H, main.VF)), "fAH": main.HA, "fAV": main.VA,
                "LBot": main.LB}

    def errors(self, summary, exact, reduced):
        if not exact:
            return {}
        scale = exact["main_tension"]
        return {"bridle_x": abs(summary["bridle_x"] - exact["bridle_x"]) / self.length,
                "bridle_z": abs(summary["bridle_z"] - exact["bridle_z"]) / self.length,
                "fairlead_tension": max(abs(a - b) / b for a, b in zip(summary["fairlead_tension"],
                                                                       exact["fairlead_tension"])),
                "fAH": abs(summary["fAH"] - exact["fAH"]) / scale, "fAV": abs(summary["fAV"] - exact["fAV"]) / scale,
                "LBot": abs(summary["LBot"] - exact["LBot"]) / self.length}

    def difference(self, a, b) -> float:
        return abs(a - b) / self.length
