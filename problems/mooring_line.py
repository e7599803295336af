"""A mooring line from an anchor to a fairlead, lying partly on the seabed: MoorPy's ``catenary()`` case.

The anchor is at the origin, the fairlead at horizontal distance ``x`` and height ``z`` above
it; the line of unstretched ``length``, axial stiffness ``EA`` (the linear law
``T = EA (a - 1)``) and wet weight ``w`` per unit length hangs between them. ``CB >= 0``: the
anchor is on a flat seabed and the grounded line feels friction ``CB w`` per unit length,
fully mobilised (MoorPy's and FAST's model); ``CB < 0``: the anchor is ``|CB|`` above the
seabed. The seabed is the framework's :class:`~cosserat_strings.problems.water.seabed.Seabed`
load, a one-sided penalty whose error (the penetration) is reported.

Results follow MoorPy's sign conventions: ``fAH``, ``fAV``, ``fBH``, ``fBV`` are the forces the
line exerts on its ends A (anchor) and B (fairlead), horizontal positive from A towards B and
vertical positive up; ``LBot`` is the length lying on the seabed.

:meth:`MooringLine.exact` is the elastic catenary with seabed contact and friction in closed
form (Jonkman, *Dynamics modeling and loads analysis of an offshore floating wind turbine*,
NREL 2007, section 4.2; Irvine 1981), its two unknowns ``H`` and ``V_F`` found by a 2 x 2
Newton solve: computed here, independently of MoorPy.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..framework import BodyForce, Fixed, Model, Prescribed, StaticSolver
from ..framework.core.errors import ConvergenceError, InputError
from ..framework.core.motion import Motion
from ..framework.core.validation import attrs_validator, integer, one_of, positive, real
from ..framework.meta.problem import Problem, Refinable
from ..framework.meta.settings import RunSettings, TimeDependent, at_rest_in
from ..materials.laws import Linear
from ..materials.tension_only import SlackLinear
from .base import PlanarScene, dim_field
from .water.bathymetry import GridSeabed, grid_of, seafloor_file, solve_by_shape
from .water.catenaries import (elastic_catenary, equal_chords, inextensible_profile, segmented_catenary,
                               segmented_profile, sloped_catenary, sloped_profile)
from .water.hydrodynamics import Current
from .water.line_types import SEGMENT_KEYS, checked_junctions, checked_segments, damping_from_ratio, motion_csv
from .water.scene import grounded_length, loads_in_water, point_bodies, static_seabed
from .water.sea_state import SeaState, wave_elevation
from .water.seabed import Seabed
from .water.statics import at_rest, solve_stiff_lines


@attrs.frozen
class MooringLine(PlanarScene, Problem, Refinable, SeaState, TimeDependent):
    """A mooring line, anchor to fairlead, partly on the seabed (MoorPy's catenary() inputs);
    with ``analysis=dynamic``, the same line in water under fairlead motion (MoorDyn's line-type
    inputs), started from its static equilibrium."""

    name = "mooring-line"
    description = "mooring line from anchor to fairlead with seabed contact and friction (MoorPy's catenary case)"
    #: The unit of each result key (SI).
    units = {"fAH": "N", "fAV": "N", "fBH": "N", "fBV": "N", "LBot": "m", "seabed_reaction": "N",
             "seabed_penetration": "m", "xi": "m", "x": "m", "z": "m", "tension": "N", "t": "s",
             "fairlead_tension": "N", "anchor_tension": "N", "fairlead_tension_max": "N",
             "fairlead_tension_min": "N", "anchor_tension_max": "N", "anchor_tension_min": "N",
             "fairlead_tension_static": "N", "after_ramp_s": "s", "wave_elevation": "m"}

    x: float = attrs.field(default=400.0, validator=attrs_validator(positive))
    z: float = attrs.field(default=200.0, validator=attrs_validator(real))
    length: float = attrs.field(default=500.0, validator=attrs_validator(positive))
    EA: float = attrs.field(default=7.51e8, validator=attrs_validator(positive))
    w: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    CB: float = attrs.field(default=0.0, validator=attrs_validator(real))
    n_points: int = attrs.field(default=40, validator=attrs_validator(integer, low=2))
    seabed_stiffness: float = attrs.field(default=1e7, validator=attrs_validator(positive))
    seabed_slope: float = attrs.field(default=0.0, validator=attrs_validator(real, low=-30.0, high=30.0))
    bathymetry: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(
        seafloor_file)))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    dim: int = dim_field()
    analysis: str = attrs.field(default="static", validator=attrs_validator(one_of, options=("static", "dynamic")))
    # -- the line in water (analysis=dynamic) --
    diameter: float = attrs.field(default=0.09, validator=attrs_validator(positive))
    mass_per_length: float | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(positive)))
    BA: float = attrs.field(default=0.0, validator=attrs_validator(real))
    Can: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    Cat: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    Cdn: float = attrs.field(default=1.2, validator=attrs_validator(real, low=0.0))
    Cdt: float = attrs.field(default=0.008, validator=attrs_validator(real, low=0.0))
    rho_water: float = attrs.field(default=1025.0, validator=attrs_validator(positive))
    g: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    kbot: float = attrs.field(default=3.0e6, validator=attrs_validator(positive))
    cbot: float = attrs.field(default=3.0e5, validator=attrs_validator(real, low=0.0))
    surge_amplitude: float = attrs.field(default=5.0, validator=attrs_validator(real))
    surge_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    heave_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    heave_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    motion: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(motion_csv)))
    ramp: float | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(real, low=0.0)))
    current: float = attrs.field(default=0.0, validator=attrs_validator(real))
    dt: float | None = RunSettings.default("dt", 0.05)
    t_end: float = RunSettings.default("t_end", 36.0)
    segments: tuple | None = attrs.field(default=None, converter=lambda v: checked_segments("segments", v),
                                         validator=attrs_validator(checked_segments))
    junctions: tuple | None = attrs.field(default=None, converter=lambda v: checked_junctions("junctions", v),
                                          validator=attrs_validator(checked_junctions))

    meanings = {
        "x": "horizontal distance from the anchor to the fairlead (a length)",
        "z": "height of the fairlead above the anchor (a length)",
        "length": "unstretched length of the line",
        "EA": "axial stiffness (a force): T = EA (a - 1)",
        "w": "wet weight per unit length (weight less buoyancy)",
        "CB": "seabed friction coefficient (>= 0, anchor on the seabed; static: fully mobilised, dynamic: "
              "regularised Coulomb); < 0: the anchor is |CB| above the seabed, friction none",
        "n_points": "number of Cosserat points from the anchor to the fairlead",
        "seabed_stiffness": "seabed penalty stiffness relative to w / length: the penetration is about "
                            "length / seabed_stiffness",
        "seabed_slope": "the seabed as a plane through the anchor's foot rising at this many degrees from the anchor "
                        "towards the fairlead (negative: falling); its force along its normal; no friction on it",
        "bathymetry": "a seabed of any shape in place of the plane: MoorDyn-C's seafloor file ('nx ny', the x values, "
                      "the y values, rows 'x y z', z from the water surface at the fairlead's height, negative down; "
                      "the anchor at x = y = 0), bilinear between its nodes; 3-D, one line type",
        "alpha": "director inertia y11 = alpha/12 (no effect on a static line)",
        "dim": "space dimension: 3, or 2 (the line lies in a vertical plane: chosen for you unless set)",
        "analysis": "static (the catenary; MoorPy's case) or dynamic (the line in water under fairlead motion, "
                    "from its static equilibrium; MoorDyn's case)",
        "diameter": "dynamic: the line's volume-equivalent diameter (buoyancy, drag)",
        "mass_per_length": "dynamic: mass per unit length; None: w / g plus the displaced water. Given, it sets "
                           "the wet weight w = (mass_per_length - rho_water pi diameter^2 / 4) g",
        "BA": "dynamic: axial internal damping, a tension per unit strain rate (N s), as MoorDyn's BA; < 0: -BA "
              "is the damping ratio of a segment's axial mode, BA = -BA (length / n_points) sqrt(EA "
              "mass_per_length), MoorDyn's -zeta",
        "Can": "dynamic: normal added-mass coefficient (of the displaced water's mass)",
        "Cat": "dynamic: tangential added-mass coefficient (MoorDyn's CaAx)",
        "Cdn": "dynamic: normal drag coefficient (on the projected area, diameter x length)",
        "Cdt": "dynamic: tangential drag coefficient (on the surface area, pi diameter x length; MoorDyn's CdAx)",
        "rho_water": "dynamic: water density",
        "g": "dynamic: gravitational acceleration",
        "kbot": "dynamic: seabed stiffness per unit area (Pa/m), as MoorDyn's kBot (times the diameter per length)",
        "cbot": "dynamic: seabed damping per unit area (Pa s/m), as MoorDyn's cBot",
        "surge_amplitude": "dynamic: fairlead surge (along anchor -> fairlead) amplitude",
        "surge_period": "dynamic: fairlead surge period",
        "heave_amplitude": "dynamic: fairlead heave amplitude",
        "heave_period": "dynamic: fairlead heave period",
        "motion": "dynamic: a CSV file of fairlead offsets t, x, y, z (in place of the sinusoids), or None",
        "ramp": "dynamic: seconds over which the fairlead motion is ramped in (smoothly); None: one surge period",
        "current": "dynamic: a uniform current along anchor -> fairlead (a speed)",
        "integrator": "dynamic: time integrator (implicit Newmark: drag needs the step's own velocity)",
        "dt": "dynamic: time step",
        "t_end": "dynamic: end time of the run",
        "record_every": "dynamic: keep every k-th step in the result",
        "force": "dynamic: run even where the integrator's stability check refuses the step",
        "segments": "line segments of their own line types, anchor first: mappings with a length and any of EA, w, "
                    "mass_per_length, diameter, n_points, BA, Cdn, Cdt, Can, Cat (the rest from the line's own); "
                    "length is then their total",
        "junctions": "point bodies where the segments join, anchor first, one entry per joint: None, or a mapping "
                     "with a mass (kg) and any of volume (m^3, displaced), CdA (m^2, dynamic drag) and Ca (dynamic "
                     "added mass of the displaced water), as MoorDyn's points: a clump weight, a buoy",
    }

    quantities = ("fBH", "fBV")
    knob = None

    def law(self):
        """``T = EA (a - 1)``, MoorPy's line; in water (dynamic) slack below a = 1 (no compression),
        as MoorDyn's lines are."""
        return Linear() if self.analysis == "static" else SlackLinear()

    def in_time(self) -> bool:
        return self.analysis == "dynamic"

    def __attrs_post_init__(self):
        if self.junctions is not None:
            joints = 0 if self.segments is None else len(self.segments) - 1
            if len(self.junctions) != joints:
                raise InputError("junctions", [None if p is None else dict(p) for p in self.junctions],
                                 f"one entry per joint of the segments ({joints}: segments has "
                                 f"{0 if self.segments is None else len(self.segments)})")
            for k, point in enumerate(self.junction_list()):
                if point is not None and self.junction_weight(point) == 0.0:
                    raise InputError(f"junctions[{k}].volume", point["volume"],
                                     "a point that is not neutrally buoyant (mass != rho_water volume)")
        if self.segments is not None:
            object.__setattr__(self, "length", float(sum(seg["length"] for seg in self.segment_list())))
            for k, seg in enumerate(self.segment_list()):
                if self.analysis == "dynamic" and seg["wet_weight"] <= 0.0:
                    raise InputError(f"segments[{k}].mass_per_length", seg["mass_per_length"],
                                     "a segment heavier than the water it displaces")
        if self.analysis == "dynamic" and self.wet_weight() <= 0.0:
            raise InputError("mass_per_length", self.mass_per_length,
                             f"a line heavier than the water it displaces (> {self._displaced():.6g} per length)")
        if self.bathymetry is not None and (self.seabed_slope or self.dim != 3 or self.segments is not None
                                            or (self.CB > 0.0 and self.analysis == "static")):
            raise InputError("bathymetry", self.bathymetry, "a grid seabed on a 3-D line (dim=3) of one line type, "
                             "without seabed_slope (the grid gives the shape), and in statics without CB > 0 (fully "
                             "mobilised friction on a grid is not modelled), or no bathymetry")
        if self.seabed_slope and self.CB > 0.0:
            raise InputError("seabed_slope", self.seabed_slope, "0 with CB > 0 (friction on a sloped seabed is not "
                             "modelled), or CB = 0")
        if self.seabed_slope and self.segments is not None:
            raise InputError("seabed_slope", self.seabed_slope, "0 with segments (a sloped seabed takes one line type)")
        if self.seabed_slope > 0.0 and self.segments is None:
            held = sloped_catenary(self.x, self.z + self.seabed_height(), self.length, self.EA, self.wet_weight(),
                                   self.seabed_slope)
            if held["LBot"] > 0.0 and held["fAH"] == 0.0:
                raise InputError("seabed_slope", self.seabed_slope, "a slope on which the grounded line stays taut "
                                 "to the anchor (on this one it lies slack from the anchor, and a frictionless slope "
                                 "cannot hold it there): a gentler slope, or a line pulled tighter")
        floor_at_fairlead = -self.seabed_height() + self.x * math.tan(math.radians(self.seabed_slope))
        if self.z < floor_at_fairlead - 1e-12 * self.length:
            raise InputError("z", self.z, f"a fairlead at or above the seabed (z >= {floor_at_fairlead:g})")
        if math.hypot(self.x, self.z) > self.length * (1.0 + 0.5):
            raise InputError("length", self.length, f"a line that reaches the fairlead without a stretch over 50 % "
                             f"(the ends are {math.hypot(self.x, self.z):.6g} apart)")

    # -- the scene ----------------------------------------------------------------------------
    def segment_list(self) -> list[dict]:
        """Every segment's properties, anchor first, the line's own where a segment gives none;
        one segment (the line) without ``segments``. Each has ``n_elems`` (its ``n_points``, or
        its share of the line's by length, at least 1), ``mass`` and ``wet_weight`` per length
        (in water: from ``mass_per_length`` where given, else from ``w``), and ``BA`` as a
        tension per strain rate (a negative one a damping ratio, as MoorDyn's)."""
        given = [dict(seg) for seg in self.segments] if self.segments is not None else [{"length": self.length}]
        total = sum(seg["length"] for seg in given)
        out = []
        for seg in given:
            full = {k: seg.get(k, getattr(self, k)) for k in SEGMENT_KEYS if k != "n_points"}
            full["n_elems"] = self.n_points if self.segments is None else \
                int(seg.get("n_points", max(1, round(self.n_points * seg["length"] / total))))
            displaced = self.rho_water * math.pi * full["diameter"] ** 2 / 4.0
            mass = seg.get("mass_per_length", None if "w" in seg else self.mass_per_length)
            if self.analysis == "dynamic" and mass is not None:
                full["mass"], full["wet_weight"] = mass, (mass - displaced) * self.g
            else:
                full["mass"], full["wet_weight"] = full["w"] / self.g + displaced, full["w"]
            full["BA"] = damping_from_ratio(full["BA"], full["length"] / full["n_elems"], full["EA"], full["mass"])
            out.append(full)
        return out

    def junction_list(self) -> list:
        """The points at the joints, anchor first (None where there is none): each with its
        ``mass``, ``volume``, ``CdA``, ``Ca`` (0 where not given) and ``node``."""
        if self.junctions is None:
            return []
        tops = np.cumsum([seg["n_elems"] for seg in self.segment_list()])
        return [None if p is None else {"volume": 0.0, "CdA": 0.0, "Ca": 0.0, **dict(p), "node": int(top)}
                for p, top in zip(self.junctions, tops)]

    def junction_weight(self, point) -> float:
        """A point's weight less its buoyancy (negative for a buoy)."""
        return (point["mass"] - self.rho_water * point["volume"]) * self.g

    def _point_groups(self, first: int, dynamic: bool, current=None, waves=None):
        """One point mass per junction point (groups ``first``, ``first + 1``, ...) and its loads
        (:func:`point_bodies`)."""
        return point_bodies([p for p in self.junction_list() if p is not None], first, self.dim, self.rho_water,
                            self.g, dynamic, current, waves)

    def sea_here(self):
        """The waves (:meth:`SeaState.sea`): the mean water level at the fairlead's height, the
        seabed under the anchor, the phase measured from the fairlead."""
        return self.sea(self.z + self.seabed_height(), self.z, (self.x, 0.0), self.g)

    def seabed_height(self) -> float:
        """The anchor's height above the seabed."""
        return max(0.0, -self.CB)

    def friction(self) -> float:
        """The seabed friction coefficient of the static line, fully mobilised (a dynamic line
        has the regularised Coulomb law instead, :meth:`sliding`)."""
        return max(0.0, self.CB) if self.analysis == "static" else 0.0

    def sliding(self) -> float:
        """The dynamic line's seabed friction coefficient, ``CB >= 0``: a regularised Coulomb
        force against the sliding velocity (below ``SLIDING_SPEED`` it fades linearly; at rest,
        and so in the static start, there is none)."""
        return max(0.0, self.CB) if self.analysis == "dynamic" else 0.0

    def _displaced(self) -> float:
        return self.rho_water * math.pi * self.diameter**2 / 4.0

    def mass(self) -> float:
        """The mass per unit length of the line in water."""
        return self.mass_per_length if self.mass_per_length is not None else self.w / self.g + self._displaced()

    def wet_weight(self) -> float:
        """Weight less buoyancy per unit length: ``w``, or from ``mass_per_length`` where given (dynamic)."""
        if self.analysis == "dynamic" and self.mass_per_length is not None:
            return (self.mass_per_length - self._displaced()) * self.g
        return self.w

    def ramp_time(self) -> float:
        """Seconds over which the fairlead motion is ramped in: ``ramp``, or one surge period."""
        return self.surge_period if self.ramp is None else self.ramp

    def motion_of_fairlead(self) -> Motion:
        base = self._ends()[-1]
        if self.motion is not None:
            return Motion.from_csv(self.motion, base, ramp=self.ramp_time())
        waves = [(0, self.surge_amplitude, self.surge_period), (self.dim - 1, self.heave_amplitude, self.heave_period)]
        return Motion(base, harmonics=[h for h in waves if h[1] != 0.0], ramp=self.ramp_time())

    def _seabed(self):
        """The static seabed under the line (:func:`static_seabed`), for the heaviest segment
        (segments of other weights rest within ``w / k`` of it)."""
        d = np.zeros(self.dim)
        d[0] = 1.0
        w = max(seg["w"] for seg in self.segment_list())
        return static_seabed(w, self.length, self.seabed_stiffness, (self.friction(), d), floor=-self.seabed_height(),
                             slope=self.gradient(), bathymetry=self.seabed_grid())

    def seabed_grid(self):
        """The seabed on a grid (:attr:`bathymetry`), its heights (MoorDyn's, from the water surface
        at the fairlead's height) in this problem's frame, or None: a plane."""
        return None if self.bathymetry is None else grid_of(str(self.bathymetry), float(self.z))

    def gradient(self) -> float:
        """The seabed's rise per unit horizontal distance from the anchor towards the fairlead."""
        return math.tan(math.radians(self.seabed_slope))

    def seabed_under(self, x) -> np.ndarray:
        """The seabed's height under horizontal positions ``x`` (from the anchor)."""
        return -self.seabed_height() + self.gradient() * np.asarray(x, dtype=float)

    def n_elems(self) -> int:
        """Elements from the anchor to the fairlead (``n_points``, or the segments' together)."""
        return sum(seg["n_elems"] for seg in self.segment_list())

    def _ends(self):
        n = self.n_elems()
        X = np.zeros((n + 1, self.dim))
        X[:, 0] = np.linspace(0.0, self.x, n + 1)
        X[:, -1] = np.linspace(0.0, self.z, n + 1)
        return X

    def _arc_lengths(self) -> np.ndarray:
        """Every node's unstretched arc length from the anchor."""
        xi = [0.0]
        for seg in self.segment_list():
            xi += list(xi[-1] + seg["length"] * np.arange(1, seg["n_elems"] + 1) / seg["n_elems"])
        return np.array(xi)

    def _segment_groups(self, law, dynamic: bool):
        """One string group per segment, consecutive, sharing the joints' nodes, and every
        node's arc length from the anchor."""
        groups, xi, start = [], [0.0], 0
        for seg in self.segment_list():
            n = seg["n_elems"]
            conn = np.stack([np.arange(start, start + n), np.arange(start + 1, start + n + 1)], axis=1)
            rho0 = seg["mass"] if dynamic else seg["w"] / 9.81
            groups.append(CosseratString(conn, P=seg["EA"], rho0=rho0, alpha=self.alpha, material=law,
                                         D=seg["length"] / n))
            xi += list(xi[-1] + seg["length"] * np.arange(1, n + 1) / n)
            start += n
        return groups, np.array(xi)

    def _weights(self, dynamic: bool):
        """The wet weight of each segment, as body forces restricted to its group."""
        out = []
        for k, seg in enumerate(self.segment_list()):
            b = np.zeros(self.dim)
            b[-1] = -(seg["wet_weight"] if dynamic else seg["w"])
            out.append(BodyForce(b, groups=[k]))
        return out

    def build(self) -> Model:
        """The line (one group per segment; the line itself is one segment), the anchor and the
        fairlead fixed, its wet weight and the seabed; in water, :meth:`_build_in_water`."""
        if self.analysis == "dynamic":
            return self._build_in_water()
        groups, xi = self._segment_groups(self.law(), dynamic=False)
        points, point_loads = self._point_groups(len(groups), dynamic=False)
        return Model(self._ends(), groups + points, constraints=[Fixed([0, -1])],
                     loads=self._weights(dynamic=False) + [self._seabed()] + point_loads, x0=self.guess(), xi=xi)

    def internal_damping(self) -> float:
        """The line's own ``BA`` as a tension per unit strain rate (N s): as given, or from a
        damping ratio ``-BA`` of the segments' axial mode (:func:`damping_from_ratio`)."""
        return damping_from_ratio(self.BA, self.length / self.n_points, self.EA, self.mass())

    def _build_in_water(self, law=None) -> Model:
        """The line in water, one group per segment (the line itself is one) with each segment's
        loads on it: its mass and added mass (``Can``, ``Cat``), the wet weight, Morison drag
        relative to the current and the waves (and the waves' push), axial damping ``BA``, a seabed of MoorDyn's stiffness and
        damping (per unit area, times the diameter) with the sliding friction; the anchor fixed
        and the fairlead moving."""
        groups, xi = self._segment_groups(self.law() if law is None else law, dynamic=True)
        flow = np.zeros(self.dim)
        flow[0] = self.current
        current = Current(flow) if self.current else None
        loads = self._weights(dynamic=True)
        sea = self.sea_here()
        water = dict(rho=self.rho_water, current=current, waves=sea)
        bed = dict(level=-self.seabed_height(), kbot=self.kbot, cbot=self.cbot, sliding=self.sliding(),
                   direction=np.eye(self.dim)[0], slope=self.gradient(), bathymetry=self.seabed_grid())
        for k, seg in enumerate(self.segment_list()):
            loads += loads_in_water(seg, k, water, bed)
        points, point_loads = self._point_groups(len(groups), dynamic=True, current=current, waves=sea)
        fairlead = Prescribed.following(self.n_elems(), self.motion_of_fairlead())
        return Model(self._ends(), groups + points, constraints=[Fixed([0]), fairlead], loads=loads + point_loads,
                     x0=self.guess(), xi=xi)

    def guess(self) -> np.ndarray:
        """The start, as mooring codes start a line: the inextensible catenary through the ends
        (resting on the seabed from the anchor where it is long enough; :func:`inextensible_profile`),
        its nodes placed at equal chords just longer than the elements, so that every element
        starts in tension (equal arcs would compress the element across the touchdown's bend by
        far more than a stiff line stretches). Newton then finds the elastic equilibrium with the
        seabed's penalty and friction."""
        floor = -self.seabed_height()
        if self.segments is not None:  # the segmented catenary, each segment at least 1e-4 stretched
            segs = self.segment_list()
            weight = sum(seg["wet_weight"] * seg["length"] for seg in segs)
            soft = [(seg["length"], min(seg["EA"], weight * 1e4), seg["wet_weight"]) for seg in segs]
            joints = self._joint_weights()
            try:
                H, _, VA, LB = segmented_catenary(self.x, self.z, soft, min(self.CB, 0.0), joints)
                px, pz = segmented_profile(soft, H, VA, LB, self._arc_lengths(), joints)
                guess = self._ends()
                guess[:, 0], guess[:, -1] = px, np.maximum(pz + 0.0, floor)
                return guess
            except ConvergenceError:
                pass  # the line's own inextensible catenary
        stretch = 1.0 + min(1e-4, 0.5 * self.w * self.length / self.EA)
        if self.seabed_slope:  # along the sloped plane, then the catenary: the sloped closed form's shape
            xs, zs = sloped_profile(self.x, self.z - floor, self.length * stretch, self.w, self.seabed_slope)
            zs = zs + floor
        else:
            xs, zs = inextensible_profile(self.x, self.z, self.length * stretch, floor)
        px, pz, _ = equal_chords(xs, zs, self.n_elems())
        guess = self._ends()
        guess[:, 0], guess[:, -1] = px, np.maximum(pz, self.seabed_under(px))  # on a sloped seabed: lifted onto it
        return guess

    def _joint_weights(self) -> list:
        """The net weight of the point at each joint (0 where none)."""
        return [0.0 if p is None else self.junction_weight(p) for p in self.junction_list()]

    def solve_static(self, model, callbacks=()):
        """Newton from :meth:`guess`; a line stiffer than ``StaticSolver.STIFF`` times its weight is
        solved first that stiff and stiffened tenfold at a time (each solve from the last shape,
        :func:`~cosserat_strings.problems.water.statics.solve_stiff_lines`), since for a
        nearly inextensible line a start a little off in shape carries forces that dwarf the
        weight. The static solver's own fallbacks follow where that fails."""
        segs = self.segment_list()
        weight = sum(seg["wet_weight"] * seg["length"] for seg in segs)
        stiffest = max(seg["EA"] for seg in segs)
        soft = StaticSolver.STIFF * weight

        def solve(m):
            return solve_stiff_lines(m, lambda: self.with_settings(EA=soft).guess(), weight, stiffest, callbacks)

        grid = self.seabed_grid()  # on a grid, from the flat seabed to its shape
        return solve(model) if grid is None else solve_by_shape(solve, model, grid)

    def static_start(self, model):
        """The model at rest in its static equilibrium with the fairlead at its mean position
        (each load as it acts at rest, :func:`~cosserat_strings.problems.water.statics.at_rest`:
        no drag in still water, no damping), with the linear law: the equilibrium is in tension,
        where the slack law is the same, and Newton's start may have slack elements, where the
        slack law has no tangent."""
        return at_rest_in(model, self.solve_static(at_rest(self._build_in_water(law=Linear()))))

    dynamic_start = static_start

    def end_tensions(self, result):
        """The tension at the fairlead and at the anchor (magnitudes of the forces the line
        exerts on its ends) at every recorded state, each (n_records,)."""
        model = result.model
        asm = model.assembler()
        top = len(self.segment_list()) - 1  # the fairlead's segment (point groups follow the segments)
        ends = [model.groups[top].conn[-1, 1], model.groups[0].conn[0, 0]]
        touching = [sum(int(np.count_nonzero(g.conn == n)) for g in model.groups) for n in ends]
        if touching == [1, 1]:  # each end on one element: its contact force is the support's force there
            pull = asm.support_forces(ends, result.t, result.x, result.v, result.acc)
            return np.linalg.norm(pull[:, 0], axis=1), np.linalg.norm(pull[:, 1], axis=1)
        fair, anchor = np.empty(len(result.t)), np.empty(len(result.t))
        for k, t in enumerate(result.t):  # a loop over records, each a vectorised assembly
            cf = asm.contact_forces(result.x[k], result.acc[k], t, result.v[k])
            fair[k], anchor[k] = np.linalg.norm(cf[top][-1, 1]), np.linalg.norm(cf[0][0, 0])
        return fair, anchor

    # -- results --------------------------------------------------------------------------------
    def summary(self, result) -> dict:
        if self.analysis == "dynamic":
            return self._summary_in_time(result)
        model, x = result.model, result.x
        cf = result.contact_forces
        seabeds = [ld for ld in model.loads if isinstance(ld, (Seabed, GridSeabed))]
        segs = self.segment_list()
        strings = model.groups[:len(segs)]  # one per segment; the junctions' point groups follow
        points = [(p["node"], self.junction_weight(p)) for p in self.junction_list() if p is not None]
        grounded, reaction = grounded_length(model, x, seabeds, strings, [seg["w"] for seg in segs], points)
        asm = model.assembler()
        pull = (asm.external_force(x, 0.0) - asm.internal_force(x)).reshape(x.shape)  # the line on its supports
        fA, fB = -pull[0], -pull[-1]
        T = np.concatenate([g.tension(x) for g in strings])
        tension = np.concatenate([[np.linalg.norm(cf[0][0, 0])], T[:-1] * 0.5 + T[1:] * 0.5,
                                  [np.linalg.norm(cf[len(segs) - 1][-1, 1])]])
        return {
            "fAH": float(-fA[0]), "fAV": float(-fA[-1]), "fBH": float(-fB[0]), "fBV": float(-fB[-1]),
            "LBot": float(grounded),
            "seabed_reaction": float(reaction),
            "seabed_penetration": self._penetration(x),
            "xi": model.xi.tolist(), "x": x[:, 0].tolist(), "z": x[:, -1].tolist(), "tension": tension.tolist(),
        }

    def _summary_in_time(self, result) -> dict:
        fair, anchor = self.end_tensions(result)
        t = np.asarray(result.t)
        ramp = self.ramp_time()
        after = t >= ramp
        if not after.any():
            after = np.ones_like(t, dtype=bool)
        return {"t": t.tolist(), "fairlead_tension": fair.tolist(), "anchor_tension": anchor.tolist(),
                "fairlead_tension_max": float(fair[after].max()), "fairlead_tension_min": float(fair[after].min()),
                "anchor_tension_max": float(anchor[after].max()), "anchor_tension_min": float(anchor[after].min()),
                "fairlead_tension_static": float(fair[0]), "after_ramp_s": float(ramp),
                "seabed_penetration": self._penetration(np.asarray(result.x)),
                **wave_elevation(self.sea_here(), (self.x, 0.0), t)}

    def _penetration(self, x) -> float:
        """The deepest any node (of any state in ``x``) lies below the seabed, along its normal."""
        x = np.asarray(x)
        grid = self.seabed_grid()
        if grid is not None:  # vertically, times the local normal's z
            return GridSeabed(grid).penetration(x)
        depth = (self.seabed_under(x[..., 0]) - x[..., -1]) * math.cos(math.radians(self.seabed_slope))
        return float(max(0.0, float(depth.max())))

    def references(self, result):
        if self.analysis == "dynamic":
            return None, None
        return super().references(result)

    def exact(self) -> dict | None:
        """The elastic catenary with seabed contact and friction (see the module docstring); with
        ``segments``, the segmented elastic catenary (:func:`segmented_catenary`; no friction:
        None for ``CB > 0``); on a bathymetry grid, none."""
        if self.bathymetry is not None:
            return None
        if self.segments is not None:
            if self.CB > 0.0:
                return None
            segs = [(seg["length"], seg["EA"], seg["w"]) for seg in self.segment_list()]
            H, VF, VA, LB = segmented_catenary(self.x, self.z, segs, self.CB, self._joint_weights())
            return {"fAH": H, "fAV": VA, "fBH": -H, "fBV": -VF, "LBot": LB}
        if self.seabed_slope:
            return sloped_catenary(self.x, self.z + self.seabed_height(), self.length, self.EA, self.w,
                                   self.seabed_slope)
        sol = elastic_catenary(self.x, self.z, self.length, self.EA, self.w, self.CB)
        s = np.linspace(0.0, self.length, 201)
        px, pz, T = sol.profile(s)
        return {"fAH": sol.HA, "fAV": sol.VA, "fBH": -sol.H, "fBV": -sol.VF, "LBot": sol.LB,
                "seabed_reaction": self.w * sol.LB, "xi": s.tolist(), "x": px.tolist(), "z": pz.tolist(),
                "tension": T.tolist()}

    def errors(self, summary, exact, reduced):
        if not exact:
            return {}
        scale = math.hypot(exact["fBH"], exact["fBV"])
        out = {k: abs(summary[k] - exact[k]) / scale for k in ("fAH", "fAV", "fBH", "fBV")}
        out["LBot"] = abs(summary["LBot"] - exact["LBot"]) / self.length
        return out


