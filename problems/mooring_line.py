"""A mooring line from an anchor to a fairlead, lying partly on the seabed: MoorPy's ``catenary()`` case.

The anchor is at the origin, the fairlead at horizontal distance ``x`` and height ``z`` above
it; the line of unstretched ``length``, axial stiffness ``EA`` (the linear law
``T = EA (a - 1)``) and wet weight ``w`` per unit length hangs between them. ``CB >= 0``: the
anchor is on a flat seabed and the grounded line feels friction ``CB w`` per unit length,
fully mobilised (MoorPy's and FAST's model); ``CB < 0``: the anchor is ``|CB|`` above the
seabed. The seabed is the framework's :class:`~cosserat_strings.framework.core.loads.Seabed`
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
import scipy.optimize
from scipy.optimize import brentq

from ..elements.cosserat_string import CosseratString
from ..elements.point_mass import PointMass
from ..framework import BodyForce, Fixed, Gravity, Model, Prescribed, StaticSolver, create_integrator
from ..framework.core.errors import ConvergenceError, InputError, SolverError
from ..framework.core.hydrodynamics import AddedMass, Buoyancy, Current, MorisonDrag, PointDrag
from ..framework.core.internal_damping import AxialDamping
from ..framework.core.loads import Seabed
from ..framework.core.motion import Motion
from ..framework.solvers.static import stiffness_continuation
from ..framework.core.validation import attrs_validator, boolean, integer, one_of, positive, real
from ..framework.meta.problem import Dynamic, Problem, Refinable
from ..materials.laws import Linear
from ..materials.tension_only import SlackLinear
from .base import PlanarScene, dim_field, dt_field, integrator_field


#: The seabed penalty's smoothing length, in units of the penetration under the line's weight.
SMOOTHING = 0.25
#: The same for the line in water: a node reaches the seabed moving, within a step, and Newton
#: needs the contact rounded over a few steps' travel (measured: 1x fails, 10x converges in
#: about 5 modified-Newton iterations a step); the line then rests about 2 w / k above the seabed.
SMOOTHING_IN_WATER = 10.0
#: The sliding speed (m/s) below which the dynamic line's seabed friction fades linearly to zero.
SLIDING_SPEED = 0.01


SEGMENT_KEYS = ("length", "EA", "w", "mass_per_length", "diameter", "n_points", "BA", "Cdn", "Cdt", "Can", "Cat")


def checked_mappings(name, value, keys, example, check_value, blanks=False):
    """A sequence of mappings, each with ``keys[0]`` and any of the other ``keys`` (``blanks``:
    entries may be None), every value checked by ``check_value(label, key, value)``; stored as
    a tuple of sorted ``(key, value)`` tuples, which it also takes back."""
    if value is None:
        return None
    if isinstance(value, dict) or not hasattr(value, "__iter__") or isinstance(value, str):
        raise InputError(name, value, f"a sequence, anchor first, e.g. {example}")
    out = []
    for k, item in enumerate(value):
        if item is None and blanks:
            out.append(None)
            continue
        if isinstance(item, tuple) and all(isinstance(pair, tuple) and len(pair) == 2 for pair in item):
            item = dict(item)  # as stored: sorted (key, value) pairs
        if not isinstance(item, dict) or keys[0] not in item:
            raise InputError(f"{name}[{k}]", item, ("None, or " if blanks else "") + f"a mapping with a '{keys[0]}' "
                             f"(and any of {', '.join(keys[1:])})")
        bad = sorted(set(item) - set(keys))
        if bad:
            raise InputError(f"{name}[{k}]", bad[0], "one of " + ", ".join(keys))
        for key, v in item.items():
            check_value(f"{name}[{k}].{key}", key, v)
        out.append(tuple(sorted(item.items())))
    return tuple(out)


def _segment_value(label, key, v):
    if key == "n_points":
        integer(label, v, low=1)
    elif key in ("length", "EA", "w", "mass_per_length", "diameter"):
        positive(label, v)
    else:
        real(label, v, low=None if key == "BA" else 0.0)


def _segments(name, value):
    """line segments, anchor first: mappings with a length and any of the line's properties"""
    out = checked_mappings(name, value, SEGMENT_KEYS, "[{'length': 100, 'w': 1000}, ...]", _segment_value)
    if out is not None and len(out) < 1:
        raise InputError(name, value, "at least one segment")
    return out


JUNCTION_KEYS = ("mass", "volume", "CdA", "Ca")


def _junctions(name, value):
    """points at the joints of the segments, anchor first: each None or a mapping with a mass
    and any of volume, CdA, Ca"""
    return checked_mappings(name, value, JUNCTION_KEYS, "[None, {'mass': 5000, 'volume': 0.6}] (one entry per joint)",
                     lambda label, key, v: positive(label, v) if key == "mass" else real(label, v, low=0.0),
                     blanks=True)


def damping_from_ratio(BA, segment_length, EA, mass) -> float:
    """``BA`` as a tension per unit strain rate: ``BA >= 0`` as given; ``BA < 0`` a damping ratio
    ``-BA`` of a segment's axial mode, ``-BA segment_length sqrt(EA mass)``, as MoorDyn sets it."""
    return BA if BA >= 0.0 else -BA * segment_length * math.sqrt(EA * mass)


def _csv_file(name, value):
    """a CSV file of fairlead offsets (rows t, x, y, z)"""
    if not isinstance(value, str) or not value.lower().endswith(".csv"):
        raise InputError(name, value, "a CSV file of fairlead offsets: rows t, x, y, z")
    return value


@attrs.frozen
class MooringLine(PlanarScene, Problem, Refinable, Dynamic):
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
             "fairlead_tension_static": "N", "after_ramp_s": "s"}

    x: float = attrs.field(default=400.0, validator=attrs_validator(positive))
    z: float = attrs.field(default=200.0, validator=attrs_validator(real))
    length: float = attrs.field(default=500.0, validator=attrs_validator(positive))
    EA: float = attrs.field(default=7.51e8, validator=attrs_validator(positive))
    w: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    CB: float = attrs.field(default=0.0, validator=attrs_validator(real))
    n_points: int = attrs.field(default=40, validator=attrs_validator(integer, low=2))
    seabed_stiffness: float = attrs.field(default=1e7, validator=attrs_validator(positive))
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
    motion: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(_csv_file)))
    ramp: float | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(real, low=0.0)))
    current: float = attrs.field(default=0.0, validator=attrs_validator(real))
    integrator: str = integrator_field()
    dt: float | None = dt_field(0.05)
    t_end: float = attrs.field(default=36.0, validator=attrs_validator(positive))
    record_every: int = attrs.field(default=1, validator=attrs_validator(integer, low=1))
    force: bool = attrs.field(default=False, validator=attrs_validator(boolean))
    segments: tuple | None = attrs.field(default=None, converter=lambda v: _segments("segments", v),
                                         validator=attrs_validator(_segments))
    junctions: tuple | None = attrs.field(default=None, converter=lambda v: _junctions("junctions", v),
                                          validator=attrs_validator(_junctions))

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
        if self.z < -self.seabed_height() - 1e-12 * self.length:
            raise InputError("z", self.z, f"a fairlead at or above the seabed (z >= {-self.seabed_height():g})")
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

    def _point_groups(self, first: int, dynamic: bool, current=None):
        """One point mass per junction point (groups ``first``, ``first + 1``, ...) and its loads
        (:func:`point_bodies`)."""
        return point_bodies([p for p in self.junction_list() if p is not None], first, self.dim, self.rho_water,
                            self.g, dynamic, current)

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
        return static_seabed(w, self.length, self.seabed_stiffness, self.friction(), d, floor=-self.seabed_height())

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
        relative to the current, axial damping ``BA``, a seabed of MoorDyn's stiffness and
        damping (per unit area, times the diameter) with the sliding friction; the anchor fixed
        and the fairlead moving."""
        groups, xi = self._segment_groups(self.law() if law is None else law, dynamic=True)
        flow = np.zeros(self.dim)
        flow[0] = self.current
        current = Current(flow) if self.current else None
        loads = self._weights(dynamic=True)
        for k, seg in enumerate(self.segment_list()):
            loads += loads_in_water(seg, k, self.rho_water, self.kbot, self.cbot, -self.seabed_height(), self.sliding(),
                                    np.eye(self.dim)[0], current)
        points, point_loads = self._point_groups(len(groups), dynamic=True, current=current)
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
        xs, zs = inextensible_profile(self.x, self.z, self.length * stretch, floor)
        px, pz, _ = equal_chords(xs, zs, self.n_elems())
        guess = self._ends()
        guess[:, 0], guess[:, -1] = px, pz
        return guess

    def _joint_weights(self) -> list:
        """The net weight of the point at each joint (0 where none)."""
        return [0.0 if p is None else self.junction_weight(p) for p in self.junction_list()]

    def solve(self, model=None, callbacks=()):
        """Newton from :meth:`guess`; a line stiffer than ``StaticSolver.STIFF`` times its weight is
        solved first that stiff and stiffened tenfold at a time (each solve from the last shape,
        :func:`~cosserat_strings.framework.solvers.static.stiffness_continuation`), since for a
        nearly inextensible line a start a little off in shape carries forces that dwarf the
        weight. The static solver's own fallbacks follow where that fails."""
        model = self.build() if model is None else model
        if self.analysis == "dynamic":
            return self._solve_in_time(model, callbacks)
        return self._solve_static(model, callbacks)

    def _solve_static(self, model, callbacks=()):
        segs = self.segment_list()
        weight = sum(seg["wet_weight"] * seg["length"] for seg in segs)
        stiffest = max(seg["EA"] for seg in segs)
        soft = StaticSolver.STIFF * weight
        return solve_stiff_lines(model, lambda: self.with_settings(EA=soft).guess(), weight, stiffest, callbacks)

    def static_start(self, model):
        """The model at rest in its static equilibrium with the fairlead at its mean position
        (each load as it acts at rest, :meth:`Load.at_rest`: no drag in still water, no damping),
        with the linear law: the equilibrium is in tension, where the slack law is the same, and
        Newton's start may have slack elements, where the slack law has no tangent."""
        static = self._build_in_water(law=Linear())
        at_rest = [ld.at_rest() for ld in static.loads]
        res = self._solve_static(static.with_loads([ld for ld in at_rest if ld is not None]))
        if res.flags:
            raise SolverError("the static equilibrium to start from is flagged (" + "; ".join(res.flags) + ")")
        return model.with_state(x0=res.x, v0=np.zeros_like(res.x))

    def _solve_in_time(self, model, callbacks=()):
        start = self.static_start(model)
        run = create_integrator(start, self.integrator, dt=self.dt, t_end=self.t_end, record_every=self.record_every,
                                force=self.force)
        return run.solve(callbacks)

    def end_tensions(self, result):
        """The tension at the fairlead and at the anchor (magnitudes of the forces the line
        exerts on its ends) at every recorded state, each (n_records,)."""
        model = result.model
        asm = model.assembler()
        fair, anchor = np.empty(len(result.t)), np.empty(len(result.t))
        top = len(self.segment_list()) - 1  # the fairlead's segment (point groups follow the segments)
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
        seabeds = [ld for ld in model.loads if isinstance(ld, Seabed)]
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
            "seabed_penetration": float(max(0.0, -self.seabed_height() - x[:, -1].min())),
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
                "seabed_penetration": float(max(0.0, -self.seabed_height() - np.asarray(result.x)[..., -1].min()))}

    def references(self, result):
        if self.analysis == "dynamic":
            return None, None
        return super().references(result)

    def exact(self) -> dict | None:
        """The elastic catenary with seabed contact and friction (see the module docstring); with
        ``segments``, the segmented elastic catenary (:func:`segmented_catenary`; no friction:
        None for ``CB > 0``)."""
        if self.segments is not None:
            if self.CB > 0.0:
                return None
            segs = [(seg["length"], seg["EA"], seg["w"]) for seg in self.segment_list()]
            H, VF, VA, LB = segmented_catenary(self.x, self.z, segs, self.CB, self._joint_weights())
            return {"fAH": H, "fAV": VA, "fBH": -H, "fBV": -VF, "LBot": LB}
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


def static_seabed(w, length, stiffness, friction, direction, floor=0.0, groups=None):
    """The seabed of a static line of wet weight ``w`` per length and ``length``: a penalty of
    stiffness ``stiffness w / length`` whose surface sits the penetration under the line's own
    weight above the seabed at ``floor``, so that a grounded line rests at the seabed's height
    (and an anchor on it carries its share of the seabed's reaction like every other grounded
    node); the penalty's error is then confined to the touchdown. ``friction`` is MoorPy's
    ``CB``, fully mobilised against ``direction`` (anchor towards fairlead)."""
    k = stiffness * w / length
    e = SMOOTHING * w / k
    return Seabed(z=floor + Seabed.resting_depth(k, e, w), stiffness=k, friction=friction, direction=direction,
                  smoothing=e, level=floor, groups=groups)


def loads_in_water(line, group, rho, kbot, cbot, level, sliding, direction, current=None):
    """The loads of a line in water on its string group ``group``, MoorDyn's line model: a
    seabed at height ``level`` of stiffness ``kbot`` and damping ``cbot`` per unit area (times
    the diameter) with the regularised sliding friction ``sliding`` against ``direction``,
    Morison drag relative to the ``current``, the axial damping ``BA`` and the added mass
    (``Can``, ``Cat``). ``line`` is a mapping with ``diameter``, ``wet_weight``, ``Cdn``, ``Cdt``,
    ``BA``, ``Can`` and ``Cat``. (The wet weight itself is a body force the caller adds.)"""
    d = line["diameter"]
    stiffness = kbot * d
    loads = [Seabed(z=level, stiffness=stiffness, damping=cbot * d, sliding=sliding, sliding_speed=SLIDING_SPEED,
                    smoothing=SMOOTHING_IN_WATER * line["wet_weight"] / stiffness, direction=direction,
                    groups=[group]),
             MorisonDrag(d, Cdn=line["Cdn"], Cdt=line["Cdt"], rho=rho, current=current, groups=[group])]
    if line["BA"] > 0.0:
        loads.append(AxialDamping(line["BA"], groups=[group]))
    if line["Can"] > 0.0 or line["Cat"] > 0.0:
        loads.append(AddedMass(d, Can=line["Can"], Cat=line["Cat"], rho=rho, groups=[group]))
    return loads


def point_bodies(points, first, dim, rho, g, dynamic, current=None):
    """One point mass per point of ``points`` (mappings with its ``node``, ``mass``, ``volume``,
    ``CdA``, ``Ca``), groups ``first``, ``first + 1``, ..., and its loads: gravity and buoyancy;
    in water (``dynamic``) also its drag ``CdA`` relative to the ``current`` and its added mass
    ``Ca rho volume`` in its inertia, as MoorDyn's points."""
    groups, loads = [], []
    down = np.zeros(dim)
    down[-1] = -g
    for point in points:
        k = first + len(groups)
        added = point["Ca"] * rho * point["volume"] if dynamic else 0.0
        groups.append(PointMass([point["node"]], m=point["mass"], volume=point["volume"], added_mass=added))
        loads += [Gravity(down, groups=[k]), Buoyancy(rho, down, groups=[k])]
        if dynamic and point["CdA"] > 0.0:
            loads.append(PointDrag(point["CdA"], rho=rho, current=current, groups=[k]))
    return groups, loads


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


def grounded_length(model, x, seabeds, strings, weights, points=()):
    """The length of line lying on the seabed at ``x`` and the seabed's total reaction: each
    node's force from ``seabeds`` over the wet weight per length of the line about it (its
    elements' halves, from the string groups ``strings`` of wet weights ``weights``: at a joint
    of two line types, their mean by length); a point body ``(node, net weight)`` in ``points``
    rests with its node's share of the line."""
    push = sum(ld.nodal_sum(model, x, 0.0)[:, -1] for ld in seabeds)
    span, weight = np.zeros(len(x)), np.zeros(len(x))
    for g, w in zip(strings, weights):
        half = 0.5 * np.asarray(g.D, dtype=float) * np.ones(g.n_elems)
        for end in range(2):
            np.add.at(span, g.conn[:, end], half)
            np.add.at(weight, g.conn[:, end], w * half)
    for node, W in points:
        weight[node] += W
    return float(np.sum(push * span / np.where(weight > 0, weight, 1.0))), float(np.sum(push))


def segmented_profile(segments, H, VA, LB, s, joints=()):
    """``x(s)``, ``z(s)`` at unstretched arc lengths ``s`` from the anchor of the segmented
    catenary with horizontal force ``H``, anchor vertical force ``VA`` and grounded length
    ``LB`` (:func:`segmented_catenary`; ``joints`` the net weights of points at the joints)."""
    s = np.asarray(s, dtype=float)
    x, z = np.zeros_like(s), np.zeros_like(s)
    for i, si in enumerate(s):
        xs = zs = s0 = 0.0
        V = VA
        for k, (length, EA, w) in enumerate(segments):
            a, b = s0, min(s0 + length, si)
            s0 += length
            if b <= a:
                break
            g = min(max(LB - a, 0.0), b - a)  # the grounded part of this piece
            xs += g * (1.0 + H / EA)
            a += g
            piece = b - a
            if piece > 0.0:
                V1 = V + w * piece
                xs += H / w * (math.asinh(V1 / H) - math.asinh(V / H)) + H * piece / EA
                zs += H / w * (math.sqrt(1 + (V1 / H) ** 2) - math.sqrt(1 + (V / H) ** 2)) \
                    + (V * piece + 0.5 * w * piece**2) / EA
                V = V1
            if b >= s0 and k < len(joints) and s0 > LB:  # past a suspended joint: its point's weight
                V += joints[k]
        x[i], z[i] = xs, zs
    return x, z


def segmented_catenary(XF, ZF, segments, CB=0.0, joints=()):
    """The elastic catenary of a line of segments ``(length, EA, w)``, anchor first, from the
    anchor (origin) to the fairlead ``(XF, ZF)``, without friction: ``(H, V_F, V_A, L_B)``, the
    horizontal force, the vertical forces at the fairlead and (up, on the line) at the anchor,
    and the grounded length. Each suspended piece is the closed-form elastic catenary of its
    segment (the vertical force grows by ``w`` per length along it); a line on the seabed
    (``CB = 0``) rests there from the anchor to the touchdown, stretched by ``H``, and leaves it
    with no vertical force. ``CB < 0``: the anchor is ``|CB|`` above the seabed, fully
    suspended (the line must not reach the seabed). ``joints[k]``: the net weight (weight less
    buoyancy; negative for a buoy) of a point body where segment ``k`` meets ``k + 1``; the
    vertical force jumps by it there (a grounded clump rests on the seabed; a grounded buoy, or
    a line a buoy lifts into a dip below the seabed, has no such equilibrium: an error). Solved
    for two unknowns by Newton (:func:`scipy.optimize.root`), independently of the finite
    elements."""
    L = sum(seg[0] for seg in segments)
    joints = tuple(float(P) for P in joints)
    if len(joints) > len(segments) - 1:
        raise ValueError(f"{len(joints)} joint loads for {len(segments) - 1} joints")
    W = sum(seg[0] * seg[2] for seg in segments) + sum(joints)
    tops = np.cumsum([seg[0] for seg in segments])  # each segment's top end (a joint, or the fairlead)

    def pieces(H, V0, start):
        """x and z over the line from arc ``start`` on, the vertical force being ``V0`` there."""
        x = z = 0.0
        s0, V = 0.0, V0
        for k, (length, EA, w) in enumerate(segments):
            a, b = max(s0, start), s0 + length
            s0 = b
            if b <= a:
                continue
            piece = b - a
            V1 = V + w * piece
            x += H / w * (math.asinh(V1 / H) - math.asinh(V / H)) + H * piece / EA
            z += H / w * (math.sqrt(1 + (V1 / H) ** 2) - math.sqrt(1 + (V / H) ** 2)) + (V * piece + 0.5 * w * piece**2) / EA
            V = V1 + (joints[k] if k < len(joints) else 0.0)
        return x, z, V

    def above_seabed(H, VA, LB):
        """Whether the line stays on or above the seabed (a buoy can lift it into a dip below)."""
        if min(joints, default=0.0) >= 0.0:
            return True  # the vertical force only grows along the line: no dip
        floor = min(CB, 0.0)
        _, pz = segmented_profile(segments, H, VA, LB, np.linspace(LB, L, 801), joints)
        return float(pz.min()) >= floor - 1e-9 * L

    def grounded(H, LB):
        x, s0 = 0.0, 0.0
        for length, EA, _ in segments:
            piece = min(max(LB - s0, 0.0), length)
            x += piece * (1.0 + H / EA)
            s0 += length
        return x

    def solve(residual, p0):
        sol = scipy.optimize.root(lambda p: np.array(residual(math.exp(p[0]), p[1])) / L, [math.log(p0[0]), p0[1]],
                                  method="hybr", tol=1e-14)
        H, q = math.exp(sol.x[0]), float(sol.x[1])
        ok = bool(np.all(np.isfinite(sol.x))) and max(abs(v) for v in residual(H, q)) < 1e-9 * L
        return ok, H, q

    start = (0.1 * abs(W) + 1e-12, 0.0, 0.0)
    if W > 0.0:
        try:  # a start: the uniform line of the same weight
            one = elastic_catenary(XF, ZF, L, min(seg[1] for seg in segments), W / L, 0.0)
            start = (one.H, one.VA, one.LB)
        except ConvergenceError:
            pass

    def suspended(H, VA):
        x, z, _ = pieces(H, VA, 0.0)
        return x - XF, z - ZF

    ok, H, VA = solve(suspended, (start[0], start[1] if start[2] == 0.0 else 0.0))
    if ok and (CB < 0 or VA >= 0.0) and above_seabed(H, VA, 0.0):
        return H, VA + W, VA, 0.0
    if CB < 0:
        raise ConvergenceError("no suspended segmented catenary for these ends")

    def touching(H, LB):
        x, z, _ = pieces(H, 0.0, LB)
        return grounded(H, LB) + x - XF, z - ZF

    def valid(H, V0, LB):
        return not any(P < 0.0 and top <= LB for P, top in zip(joints, tops)) and above_seabed(H, V0, LB)

    # The vertical force jumps at a loaded joint, where the residual in LB jumps too: Newton
    # starts once between every two such joints and, for a clump, the touchdown is also sought
    # at the joint itself (the line leaving the seabed at the clump, with a vertical force V0
    # in [0, P] just past it).
    marks = sorted({0.0, L, *(top for P, top in zip(joints, tops) if P != 0.0)})
    starts = [(start[0], start[2])]
    if len(marks) > 2:
        starts += [(start[0], 0.5 * (lo + hi)) for lo, hi in zip(marks[:-1], marks[1:])]
    if any(joints):
        try:  # the same line without its points: right where they all lie on the seabed
            H0, _, _, LB0 = segmented_catenary(XF, ZF, segments, CB)
            starts.insert(0, (H0, LB0))
        except ConvergenceError:
            pass
    for p0 in starts:
        ok, H, LB = solve(touching, p0)
        if ok and 0.0 <= LB <= L and valid(H, 0.0, LB):
            return H, pieces(H, 0.0, LB)[2], 0.0, LB
    for P, top in zip(joints, tops):
        if P <= 0.0:
            continue

        def pinned(H, V0, top=top):
            x, z, _ = pieces(H, V0, top)
            return grounded(H, top) + x - XF, z - ZF

        ok, H, V0 = solve(pinned, (start[0], 0.5 * P))
        if ok and 0.0 <= V0 <= P and valid(H, V0, top):
            return H, pieces(H, V0, top)[2], 0.0, top
    raise ConvergenceError("the segmented catenary with seabed contact did not solve")


def inextensible_profile(XF, ZF, L, floor, samples=16001):
    """Points ``(x, z)`` along the inextensible catenary of length ``L`` from the origin to
    ``(XF, ZF)`` over a flat seabed at height ``floor <= 0``: lying on it from the anchor to a
    touchdown where the line is long enough (anchor on the seabed), else hanging free (a
    straight line where it is too short to sag). The start of :meth:`MooringLine.guess`."""
    t = np.linspace(0.0, 1.0, samples)
    reach = math.hypot(XF, ZF)
    if L <= reach * (1.0 + 1e-12):
        return XF * t, ZF * t
    if floor == 0.0 and ZF > 0.0 and L - ZF < XF:  # touchdown: a = (Ls^2 - ZF^2) / (2 ZF), x_s = a asinh(Ls / a)
        def gap(Ls):
            a = (Ls * Ls - ZF * ZF) / (2.0 * ZF)
            return (L - Ls) + a * math.asinh(Ls / a) - XF
        lo, hi = ZF * (1.0 + 1e-12), L
        if gap(lo) > 0.0 > gap(hi) or gap(lo) < 0.0 < gap(hi):
            Ls = brentq(gap, lo, hi, xtol=1e-12 * L)
            a = (Ls * Ls - ZF * ZF) / (2.0 * ZF)
            x_td = L - Ls
            xs = XF * t
            zs = np.where(xs <= x_td, 0.0, a * (np.cosh((xs - x_td) / a) - 1.0))
            return xs, zs
    # free hanging: L^2 - ZF^2 = (2 a sinh(XF / (2 a)))^2, then the vertex from the end heights
    k = math.sqrt(L * L - ZF * ZF)
    a = brentq(lambda a: 2.0 * a * math.sinh(XF / (2.0 * a)) - k, XF / 1400.0, 1e6 * (L + XF))
    xv = 0.5 * XF - a * math.atanh(ZF / L)  # ZF / L = tanh((XF - 2 xv) / (2 a))
    xs = XF * t
    zs = a * (np.cosh((xs - xv) / a) - math.cosh(xv / a))
    return xs, np.maximum(zs, floor)


def equal_chords(xs, zs, n, sweeps=8):
    """``n + 1`` points on the polyline ``(xs, zs)`` from its first to its last point with equal
    chords between neighbours; returns their x, z and the sum of the chords. The arc between
    neighbours is rescaled by its arc-to-chord ratio a few times (each sweep is one
    vectorised pass), which equalises the chords where the curve bends."""
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(zs)))])
    s = np.linspace(0.0, arc[-1], n + 1)
    for _ in range(sweeps):
        px, pz = np.interp(s, arc, xs), np.interp(s, arc, zs)
        chord = np.maximum(np.hypot(np.diff(px), np.diff(pz)), 1e-300)
        steps = np.diff(s) / chord  # arc per unit chord on each segment
        s = np.concatenate([[0.0], np.cumsum(steps / steps.sum() * arc[-1])])
        s[-1] = arc[-1]
    px, pz = np.interp(s, arc, xs), np.interp(s, arc, zs)
    return px, pz, float(np.hypot(np.diff(px), np.diff(pz)).sum())


@attrs.frozen
class CatenarySolution:
    """The elastic catenary with the seabed: fairlead forces ``H`` (horizontal) and ``VF``
    (vertical, up), anchor forces ``HA``, ``VA``, grounded length ``LB``."""

    H: float
    VF: float
    HA: float
    VA: float
    LB: float
    EA: float
    w: float
    CB: float
    L: float

    def tension(self, s):
        s = np.asarray(s, dtype=float)
        if self.LB > 0.0:
            ground = np.maximum(self.H + self.CB * self.w * (s - self.LB), 0.0) if self.CB > 0 else np.full_like(s, self.H)
            hang = np.hypot(self.H, self.w * (s - self.LB))
            return np.where(s <= self.LB, ground, hang)
        return np.hypot(self.H, self.VA + self.w * s)

    def profile(self, s):
        """``x(s)``, ``z(s)`` (from the anchor) and the tension along the unstretched arc length."""
        s = np.asarray(s, dtype=float)
        H, w, EA, LB = self.H, self.w, self.EA, self.LB
        T = self.tension(s)
        if LB > 0.0:
            sg = np.minimum(s, LB)
            if self.CB > 0:  # the stretch of the grounded part: the integral of T / EA
                s0 = max(LB - H / (self.CB * w), 0.0)
                u = np.maximum(sg - s0, 0.0)
                Ta = max(H - self.CB * w * LB, 0.0)
                stretch = (Ta * u + 0.5 * self.CB * w * u * u) / EA
            else:
                stretch = H * sg / EA
            xg = sg + stretch
            r = np.maximum(s - LB, 0.0)
            x = xg + H / w * np.arcsinh(w * r / H) + H * r / EA
            z = H / w * (np.sqrt(1.0 + (w * r / H) ** 2) - 1.0) + w * r * r / (2.0 * EA)
            return x, z, T
        VA = self.VA
        x = H / w * (np.arcsinh((VA + w * s) / H) - np.arcsinh(VA / H)) + H * s / EA
        z = H / w * (np.sqrt(1.0 + ((VA + w * s) / H) ** 2) - np.sqrt(1.0 + (VA / H) ** 2)) \
            + (VA * s + 0.5 * w * s * s) / EA
        return x, z, T


def elastic_catenary(XF, ZF, L, EA, w, CB=0.0) -> CatenarySolution:
    """Solve the elastic catenary from the anchor (origin) to the fairlead ``(XF, ZF)``: fully
    suspended, or (anchor on the seabed, ``CB >= 0``) resting on it from the anchor to the
    touchdown with friction ``CB w`` per length. ``CB < 0``: the anchor is ``|CB|`` above the
    seabed and the line must not reach it (else ``ConvergenceError``)."""
    floor = -max(0.0, -CB)
    mu = max(0.0, CB)

    def suspended(H, VF):
        VA = VF - w * L
        fx = H / w * (math.asinh(VF / H) - math.asinh(VA / H)) + H * L / EA - XF
        fz = H / w * (math.sqrt(1 + (VF / H) ** 2) - math.sqrt(1 + (VA / H) ** 2)) + (VF * L - 0.5 * w * L * L) / EA - ZF
        return fx, fz

    def touching(H, VF):
        LB = L - VF / w
        extra = (LB - H / (mu * w)) if mu > 0 else 0.0
        fric = mu * w / (2 * EA) * (-LB * LB + extra * max(extra, 0.0)) if mu > 0 else 0.0
        fx = LB + H / w * math.asinh(VF / H) + H * L / EA + fric - XF
        fz = H / w * (math.sqrt(1 + (VF / H) ** 2) - 1) + VF * VF / (2 * EA * w) - ZF
        return fx, fz

    # Jonkman's start: lambda from the inextensible geometry
    reach = math.hypot(XF, ZF)
    lam = math.sqrt(3.0 * ((L * L - ZF * ZF) / (XF * XF) - 1.0)) if L > reach and XF > 0 else 0.2
    lam = max(lam, 1e-3)
    H0 = max(abs(w * XF / (2.0 * lam)), 1e-6 * w * L)
    V0 = 0.5 * w * (ZF / math.tanh(lam) + L)

    def solve(eqs, H0, V0):
        def f(p):
            H, VF = math.exp(p[0]), p[1]
            return np.array(eqs(H, VF)) / max(L, 1.0)
        sol = scipy.optimize.root(f, [math.log(H0), V0], method="hybr", tol=1e-14)
        H, VF = math.exp(sol.x[0]), float(sol.x[1])
        ok = bool(np.all(np.isfinite(sol.x))) and max(abs(v) for v in eqs(H, VF)) < 1e-9 * max(L, 1.0)
        return ok, H, VF

    ok, H, VF = solve(suspended, H0, V0)
    if not ok and reach >= L * (1.0 - 1e-3):  # a taut line: start from the tension of its stretch
        T = EA * max(reach / L - 1.0, 0.0) + 0.5 * w * L
        ok, H, VF = solve(suspended, max(T * XF / reach, 1e-6 * w * L), T * ZF / reach + 0.5 * w * L)
    if ok and VF - w * L >= 0.0 or (ok and CB < 0):
        sol = CatenarySolution(H, VF, H, VF - w * L, 0.0, EA, w, mu, L)
        if CB < 0:
            s = np.linspace(0.0, L, 2001)
            if sol.profile(s)[1].min() < floor - 1e-9 * L:
                raise ConvergenceError("the suspended line reaches the seabed below a raised anchor: not covered "
                                       "by this closed form")
        return sol
    if CB < 0:
        raise ConvergenceError("no suspended elastic catenary for these ends")
    ok, H, VF = solve(touching, H0, min(max(V0, 1e-3 * w * L), 0.999 * w * L))
    if not ok or not 0.0 <= VF <= w * L:
        raise ConvergenceError("the elastic catenary with seabed contact did not solve")
    LB = L - VF / w
    return CatenarySolution(H, VF, max(H - mu * w * LB, 0.0), 0.0, LB, EA, w, mu, L)
