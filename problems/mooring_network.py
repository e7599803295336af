"""A network of mooring lines joined at points, as MoorPy and MoorDyn describe one: fixed
points (anchors, fairleads) and free connection points (bridle points, clumps, buoys),
and lines of their own line types between them, over a flat seabed at ``z = 0``.

``points`` is a sequence of mappings, each with a ``position`` ``[x, y, z]`` (a fixed
point's place; a free point's start), and optionally ``fixed`` (default False), ``vessel``
(a fixed point that moves with the vessel in dynamics) and either ``weight`` (a free point's
net weight: weight less buoyancy, negative for a buoy) or MoorDyn's point body: ``mass``,
``volume``, ``CdA``, ``Ca``. ``lines`` is a sequence of mappings, each with its ``ends``
``[i, j]`` (indices into ``points``), ``length`` (unstretched), ``EA``, ``w`` (wet weight
per length) or ``mass_per_length``, and optionally ``n_points``, ``CB`` (seabed friction,
fully mobilised as MoorPy's in statics; for a line whose lower end rests on the seabed) and
MoorDyn's line type in water (``diameter``, ``BA``, ``Cdn``, ``Cdt``, ``Can``, ``Cat``). A
line without ``n_points`` takes ``n_points x length / (the longest line's length)``, at
least 2, so that one knob refines the whole network.

``analysis=dynamic`` puts the network in water, as MoorDyn models it: each line with its
drag relative to a ``current``, added mass, axial damping and MoorDyn's seabed (``kbot``,
``cbot``), the tension-only law; each point body with its weight, buoyancy, drag and added
mass. It starts at rest in its static equilibrium in water, and the vessel's points surge
and heave (sinusoids ramped in over ``ramp``).

The scene is one string group per line; the lines share the points' nodes, so any number
of elements meet at a point. The nodes are renumbered by reverse Cuthill-McKee
(:func:`scipy.sparse.csgraph.reverse_cuthill_mckee`) so that the free-dof matrices stay
narrow-banded whatever the network's shape. Each line carries its wet weight and its own
seabed (with its friction against the direction from its lower end to its upper end); a
free point carries its net weight.

:meth:`MooringNetwork.exact` is independent of the finite elements: the free points'
positions are the root of their force balances, three per point, where each line's pull
on its ends is the closed-form elastic catenary in its vertical plane
(:func:`~cosserat_strings.problems.water.catenaries.elastic_catenary`: with seabed contact
and friction where its lower end rests on the seabed, fully suspended otherwise), solved
by a damped Newton iteration from the given starts. It does not cover a free point that
rests on the seabed (its contact is not in the balance), a line that reaches the seabed
from a raised end, or a vertical line; there it raises, and the finite elements start from
the given starts. MoorPy's quasi-static ``System``
makes the same model. By default (``start=catenary``) the finite elements start from it, as
mooring codes start their statics from catenaries; their equilibrium does not depend on it
(``start=given`` finds the same, more slowly).
"""
from __future__ import annotations

import math
from pathlib import Path

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..framework import BodyForce, Fixed, Model, NodalForce, Prescribed
from ..framework.core.errors import InputError, SolverError
from ..framework.core.validation import attrs_validator, boolean, integer, one_of, positive, real
from ..framework.meta.problem import Problem, Refinable
from ..framework.meta.settings import RunSettings, TimeDependent, at_rest_in
from ..materials.laws import Linear
from ..materials.tension_only import SlackLinear
from .water.hydrodynamics import Current
from .water.line_types import (LINE_DEFAULTS, body_motion_csv, checked_lines, checked_point, checked_points,
                               damping_from_ratio)
from .water.bathymetry import Bathymetry, GridSeabed, grid_of, seafloor_file, solve_by_shape
from .water.failures import LineFailure, check_against, checked_failures, network_after
from .water.moordyn import FIXED, FREE, VESSEL, input_text, write_out
from .water.system_files import moordyn_file, network_of, read_input_cached
from .water.vessel import RigidMotion, body_stiffness
from .water.network import closed_form_balance, layout, line_start, vertical_plane
from .water.scene import grounded_length, loads_in_water, point_bodies, static_seabed
from .water.sea_state import SeaState, wave_elevation
from .water.seabed import Seabed
from .water.statics import at_rest, solve_stiff_lines


def _ends_at_points(lines, kept, n_points):
    """Each line's ends as points of the network before its failures (-1: a failure's new point),
    from a network after them (:func:`~cosserat_strings.problems.water.failures.network_after`)."""
    original = {int(v): j for j, v in enumerate(kept) if v >= 0}
    return [[original[e] if original[e] < n_points else -1 for e in ln["ends"]] for ln in lines]


def _bridle_points():
    return ({"position": [0.0, 0.0, 0.0], "fixed": True}, {"position": [370.0, 0.0, 140.0], "weight": 5e3},
            {"position": [400.0, 20.0, 200.0], "vessel": True}, {"position": [400.0, -20.0, 200.0], "vessel": True})


def _bridle_lines():
    return ({"ends": [0, 1], "length": 450.0, "EA": 7.51e8, "w": 200.0},
            {"ends": [1, 2], "length": 60.0, "EA": 3.0e8, "w": 60.0},
            {"ends": [1, 3], "length": 60.0, "EA": 3.0e8, "w": 60.0})


@attrs.frozen
class MooringNetwork(Problem, Refinable, SeaState, TimeDependent):
    """Mooring lines of their own line types joined at fixed and free points, over a flat seabed;
    with ``analysis=dynamic``, in water, the vessel's points moving."""

    name = "mooring-network"
    description = ("mooring lines joined at fixed and free points (MoorPy's and MoorDyn's line networks): statics, "
                   "or dynamics in water with the vessel's points moving")
    #: The unit of each result key (SI).
    units = {"positions": "m", "end_tensions": "N", "LBot": "m", "fixed_forces": "N", "seabed_reaction": "N",
             "t": "s", "fairlead_ends": "1 (line, end) pairs", "fairlead_tension": "N",
             "fairlead_tension_max": "N", "fairlead_tension_min": "N", "free_points": "1 (point indices)",
             "paths": "m", "after_ramp_s": "s", "wave_elevation": "m",
             "failures": "s (t), N (tension); point and lines: indices",
             "vessel_stiffness": "N/m, N/rad (rows: force, force, force, moment, moment, moment; columns: surge, "
                                 "sway, heave in m, roll, pitch, yaw in rad)"}

    points: tuple = attrs.field(factory=_bridle_points, converter=lambda v: checked_points("points", v),
                                validator=attrs_validator(checked_points))
    lines: tuple = attrs.field(factory=_bridle_lines, converter=lambda v: checked_lines("lines", v),
                               validator=attrs_validator(checked_lines))
    n_points: int = attrs.field(default=40, validator=attrs_validator(integer, low=2))
    seabed_stiffness: float = attrs.field(default=1e7, validator=attrs_validator(positive))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    start: str = attrs.field(default="catenary", validator=attrs_validator(one_of, options=("catenary", "given")))
    analysis: str = attrs.field(default="static", validator=attrs_validator(one_of, options=("static", "dynamic")))
    # -- in water (analysis=dynamic) --
    rho_water: float = attrs.field(default=1025.0, validator=attrs_validator(positive))
    g: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    kbot: float = attrs.field(default=3.0e6, validator=attrs_validator(positive))
    cbot: float = attrs.field(default=3.0e5, validator=attrs_validator(real, low=0.0))
    current: float = attrs.field(default=0.0, validator=attrs_validator(real))
    surge_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    surge_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    heave_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    heave_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    ramp: float | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(real, low=0.0)))
    sway_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    sway_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    roll_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    roll_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    pitch_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    pitch_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    yaw_amplitude: float = attrs.field(default=0.0, validator=attrs_validator(real))
    yaw_period: float = attrs.field(default=12.0, validator=attrs_validator(positive))
    motion: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(body_motion_csv)))
    reference: tuple | None = attrs.field(default=None, converter=lambda v: None if v is None else checked_point(
        "reference", v), validator=attrs.validators.optional(attrs_validator(checked_point)))
    stiffness: bool = attrs.field(default=False, validator=attrs_validator(boolean))
    moordyn: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(moordyn_file)))
    bathymetry: str | None = attrs.field(default=None, validator=attrs.validators.optional(attrs_validator(
        seafloor_file)))
    failures: tuple = attrs.field(default=(), converter=lambda v: checked_failures("failures", v),
                                  validator=attrs_validator(checked_failures))
    dt: float | None = RunSettings.default("dt", 0.1)
    t_end: float = RunSettings.default("t_end", 36.0)

    meanings = {
        "points": "fixed and free points: mappings with a position [x, y, z] (a free point's start) and any of "
                  "fixed (default False), vessel (a fixed point that moves with the vessel, dynamic), weight (a free "
                  "point's net weight; negative: a buoy), or mass (kg) with volume (m^3), CdA (m^2) and Ca (of the "
                  "displaced water), as MoorDyn's points (the net weight is then (mass - rho_water volume) g)",
        "lines": "lines between points: mappings with ends [i, j], length, EA, w (wet weight per length) or "
                 "mass_per_length, and any of n_points, CB (seabed friction of a line resting on the seabed: static "
                 "fully mobilised, dynamic regularised), and in water diameter (0.09), BA, Cdn (1.2), Cdt (0.008), "
                 "Can (1), Cat (0), MoorDyn's line type (a mass_per_length sets w = (mass_per_length - rho_water "
                 "pi diameter^2 / 4) g)",
        "n_points": "Cosserat points of the longest line (a line without its own n_points takes its share by "
                    "length, at least 2)",
        "seabed_stiffness": "seabed penalty stiffness relative to w / length (as mooring-line's)",
        "alpha": "director inertia y11 = alpha/12 (no effect on the statics)",
        "start": "catenary: Newton starts with the free points where the lines' closed-form catenaries balance "
                 "(as mooring codes start their statics; the given starts where that fails); given: at the given "
                 "starts. The equilibrium found is the same",
        "analysis": "static (the equilibrium) or dynamic (in water, from the static equilibrium at rest, the "
                    "vessel's points moving)",
        "rho_water": "water density (buoyancy of points with a volume; dynamic: drag, added mass)",
        "g": "gravitational acceleration (points with a mass; lines with a mass_per_length)",
        "kbot": "dynamic: seabed stiffness per unit area (Pa/m), as MoorDyn's kBot",
        "cbot": "dynamic: seabed damping per unit area (Pa s/m), as MoorDyn's cBot",
        "current": "dynamic: a uniform current along +x (a speed)",
        "surge_amplitude": "dynamic: the vessel points' surge (along +x) amplitude",
        "surge_period": "dynamic: the vessel points' surge period",
        "heave_amplitude": "dynamic: the vessel points' heave amplitude",
        "heave_period": "dynamic: the vessel points' heave period",
        "ramp": "dynamic: seconds over which the vessel's motion is ramped in (smoothly); None: one surge period",
        "sway_amplitude": "dynamic: the vessel's sway (along +y) amplitude (m)",
        "sway_period": "dynamic: the vessel's sway period (s)",
        "roll_amplitude": "dynamic: the vessel's roll (about x) amplitude (deg)",
        "roll_period": "dynamic: the vessel's roll period (s)",
        "pitch_amplitude": "dynamic: the vessel's pitch (about y) amplitude (deg)",
        "pitch_period": "dynamic: the vessel's pitch period (s)",
        "yaw_amplitude": "dynamic: the vessel's yaw (about z) amplitude (deg)",
        "yaw_period": "dynamic: the vessel's yaw period (s)",
        "motion": "dynamic: a CSV file of the vessel's motion, rows t, x, y, z, roll, pitch, yaw (m, deg), in place "
                  "of the sinusoids, or None",
        "reference": "the vessel's reference point [x, y, z] (its rotations and the stiffness are about it); None: "
                     "the origin at the water line of a MoorDyn file, else the vessel points' centroid",
        "stiffness": "static: also the vessel's 6 x 6 mooring stiffness (vessel_stiffness: N/m, N/rad, N m/m, "
                     "N m/rad), condensed from the converged tangent",
        "moordyn": "a MoorDyn v2 input file, or MoorPy's YAML (.yaml; z from the water surface, negative down): "
                   "its points, lines, line types and options replace points, lines, rho_water, g, kbot, cbot and "
                   "the lines' CB (WaveKin 7: waves, from wave_frequencies.txt beside it, as MoorDyn reads it); a "
                   "MoorDyn file's OUTPUTS are written to <out>/<stem>.out",
        "bathymetry": "a seabed of any shape: MoorDyn-C's seafloor file ('nx ny', the x values, the y values, rows "
                      "'x y z', z from the water surface at the water depth, negative down), bilinear between its "
                      "nodes, in place of the flat seabed (no CB); a MoorDyn file's SeafloorFile sets it",
        "failures": "dynamic: lines that break, as MoorDyn-F's FAILURE rows: mappings with a point (index), the "
                    "lines (indices) it releases, and a time (s) and/or a tension (N; of a released line's end "
                    "segment there) at which they break, whichever comes first; the lines released stay joined at "
                    "a new free point. A MoorDyn file's FAILURE section sets them",
        "integrator": "dynamic: time integrator (implicit Newmark: drag needs the step's own velocity)",
        "dt": "dynamic: time step",
        "t_end": "dynamic: end time of the run",
        "record_every": "dynamic: keep every k-th step in the result",
        "force": "dynamic: run even where the integrator's stability check refuses the step",
    }

    quantities = ("positions",)

    def __attrs_post_init__(self):
        if self.moordyn is not None:  # the file's network and water, in this problem's frame (seabed z = 0)
            for key, value in network_of(read_input_cached(self.moordyn)).items():
                object.__setattr__(self, key, value)
        points, lines = self.point_list(), self.line_list()
        n = len(points)
        used = np.zeros(n, dtype=int)
        for k, line in enumerate(lines):
            i, j = line["ends"]
            if max(i, j) >= n or i == j:
                raise InputError(f"lines[{k}].ends", [i, j], f"two different points of the {n} given (0 .. {n - 1})")
            a, b = points[i]["position"], points[j]["position"]
            if np.linalg.norm(b - a) > 1.5 * line["length"] and points[i]["fixed"] and points[j]["fixed"]:
                raise InputError(f"lines[{k}].length", line["length"], "a line that reaches between its fixed "
                                 f"ends ({np.linalg.norm(b - a):.6g} apart) without a stretch over 50 %")
            used[[i, j]] += 1
        for i, point in enumerate(points):
            if used[i] == 0:
                raise InputError(f"points[{i}]", self.points[i], "a point that some line ends at")
            if point["fixed"] and (point["weight"] or point["mass"]):
                key = "weight" if point["weight"] else "mass"
                raise InputError(f"points[{i}].{key}", point[key], "0 on a fixed point (its support carries it)")
            if "weight" in dict(self.points[i]) and "mass" in dict(self.points[i]):
                raise InputError(f"points[{i}].weight", point["weight"], "a weight or a mass, not both")
        for k, line in enumerate(lines):
            if line["w"] <= 0.0:
                raise InputError(f"lines[{k}].mass_per_length", line["mass_per_length"],
                                 "a line heavier than the water it displaces")
        if all(not p["fixed"] for p in points):
            raise InputError("points", "no fixed point", "at least one fixed point (an anchor)")
        check_against(self.failures, points, lines)
        if self.bathymetry is not None and self.analysis == "static" and any(line["CB"] for line in lines):
            raise InputError("bathymetry", self.bathymetry, "a flat seabed where a line has CB > 0 in statics "
                             "(fully mobilised friction on a seabed given as a grid is not modelled; in dynamics it "
                             "slides in the local tangent plane), or CB = 0")
        if self.failures and self.analysis != "dynamic":
            raise InputError("failures", [dict(f) for f in self.failures], "no failures in a static analysis (a line "
                             "breaks in time: analysis=dynamic), or analysis=dynamic")

    # -- the scene ------------------------------------------------------------------------------
    def point_list(self) -> list[dict]:
        """Each point with its defaults filled in (position as an array; ``weight`` its net
        weight, from its mass and volume where given)."""
        out = []
        for p in self.points:
            p = dict(p)
            vessel = bool(p.get("vessel", False))
            mass, volume = float(p.get("mass", 0.0)), float(p.get("volume", 0.0))
            weight = float(p["weight"]) if "weight" in p else (mass - self.rho_water * volume) * self.g
            out.append({"position": np.asarray(p["position"], dtype=float), "fixed": bool(p.get("fixed", False)) or vessel,
                        "vessel": vessel, "weight": weight, "mass": mass, "volume": volume,
                        "CdA": float(p.get("CdA", 0.0)), "Ca": float(p.get("Ca", 0.0))})
        return out

    def line_list(self) -> list[dict]:
        """Each line with its defaults filled in (``n_elems``: its Cosserat points; ``w`` its wet
        weight, from its mass per length where given; ``mass`` its mass per length in water)."""
        raw = [dict(line) for line in self.lines]
        longest = max(line["length"] for line in raw)
        out = []
        for line in raw:
            n = line.get("n_points") or max(2, round(self.n_points * line["length"] / longest))
            item = {**LINE_DEFAULTS, **{k: float(v) for k, v in line.items() if k in LINE_DEFAULTS}}
            displaced = self.rho_water * math.pi * item["diameter"] ** 2 / 4.0
            mpl = line.get("mass_per_length")
            w = float(line["w"]) if "w" in line else (float(mpl) - displaced) * self.g
            item.update(ends=tuple(int(e) for e in line["ends"]), length=float(line["length"]), EA=float(line["EA"]),
                        w=w, wet_weight=w, mass_per_length=mpl, mass=float(mpl) if mpl is not None else w / self.g + displaced,
                        CB=float(line.get("CB", 0.0)), n_elems=int(n))
            # BA < 0: a damping ratio of a segment's axial mode, as MoorDyn takes it (N s from here on)
            item["BA"] = damping_from_ratio(item["BA"], item["length"] / item["n_elems"], item["EA"], item["mass"])
            out.append(item)
        return out

    def in_time(self) -> bool:
        return self.analysis == "dynamic"

    def layout(self):
        """``(point_node, line_nodes)``: each point's node and each line's nodes
        (:func:`~cosserat_strings.problems.water.network.layout`)."""
        return layout(len(self.points), self.line_list())

    def build(self) -> Model:
        """One string group per line, sharing the points' nodes; the fixed points held; each
        line's wet weight and seabed; each free point's net weight; in water (``analysis=dynamic``,
        :meth:`_build_in_water`) the lines' and the points' MoorDyn loads and the vessel's
        points moving. Each line starts on its inextensible catenary between its ends' starts
        (:attr:`start`)."""
        if self.analysis == "dynamic":
            return self._build_in_water()
        groups, loads, constraints, X, start, xi = self._scene(dynamic=False, law=Linear())
        return Model(X, groups, constraints=constraints, loads=loads, x0=start, xi=xi)

    def _scene(self, dynamic: bool, law, network=None):
        """The groups, loads, constraints, reference positions, start and arc lengths; of the
        network ``(points, lines)`` after failures (:func:`~cosserat_strings.problems.water.failures.network_after`)
        where given, else of this one."""
        points, lines = (self.point_list(), self.line_list()) if network is None else network
        if self.start == "catenary" and network is None:
            try:
                for point, position in zip(points, self.exact()["positions"]):
                    point["position"] = np.asarray(position)
            except SolverError:
                pass  # the given starts
        point_node, line_nodes = layout(len(points), lines)
        n_nodes = int(max(nodes.max() for nodes in line_nodes)) + 1
        X, start, xi = np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3)), np.zeros(n_nodes)
        groups, loads = [], []
        flow = Current([self.current, 0.0, 0.0]) if dynamic and self.current else None
        sea = self.sea_here() if dynamic else None
        grid = self.seabed_grid()
        for k, (line, nodes) in enumerate(zip(lines, line_nodes)):
            a, b = (points[e]["position"] for e in line["ends"])
            X[nodes] = a + np.outer(np.linspace(0.0, 1.0, nodes.size), b - a)
            start[nodes] = line_start(a, b, line)
            xi[nodes[1:-1]] = line["length"] * np.arange(1, nodes.size - 1) / (nodes.size - 1)
            groups.append(CosseratString(np.stack([nodes[:-1], nodes[1:]], axis=1), P=line["EA"],
                                         rho0=line["mass"] if dynamic else line["w"] / 9.81, alpha=self.alpha,
                                         material=law, D=line["length"] / line["n_elems"]))
            direction = vertical_plane(a, b)[4]  # friction: against the way from the lower end to the upper
            loads.append(BodyForce([0.0, 0.0, -line["w"]], groups=[k]))
            if dynamic:
                loads += loads_in_water(line, k, dict(rho=self.rho_water, current=flow, waves=sea),
                                        dict(level=0.0, kbot=self.kbot, cbot=self.cbot, sliding=line["CB"],
                                             direction=direction, bathymetry=grid))
            else:
                loads.append(static_seabed(line["w"], line["length"], self.seabed_stiffness, (line["CB"], direction),
                                           groups=[k], bathymetry=grid))
        bodies = []
        for i, point in enumerate(points):
            node = int(point_node[i])
            start[node] = X[node] = point["position"]
            if point["mass"] > 0.0:
                bodies.append({"node": node, **{key: point[key] for key in ("mass", "volume", "CdA", "Ca")}})
            elif point["weight"]:
                loads.append(NodalForce([node], [0.0, 0.0, -point["weight"]]))
        points_groups, point_loads = point_bodies(bodies, len(groups), 3, self.rho_water, self.g, dynamic, flow, sea)
        fixed = [int(point_node[i]) for i, p in enumerate(points) if p["fixed"] and not (dynamic and p["vessel"])]
        constraints = [Fixed(fixed)] if fixed else []
        if dynamic:
            body = self.vessel_body()
            constraints += [Prescribed.following(int(point_node[i]), body.point(p["position"]))
                            for i, p in enumerate(points) if p["vessel"]]
        return groups + points_groups, loads + point_loads, constraints, X, start, xi

    def water_depth(self) -> float:
        """The water's depth over the seabed at z = 0: a MoorDyn file's WtrDpth, else the highest point's height."""
        if self.moordyn is not None:
            return read_input_cached(self.moordyn).depth
        return float(max(p["position"][2] for p in self.point_list()))

    def seabed_grid(self) -> Bathymetry | None:
        """The seabed on a grid (:attr:`bathymetry`), its heights from the water surface moved
        to this problem's frame (up from the flat seabed at :meth:`water_depth` below the
        surface), or None: flat."""
        return None if self.bathymetry is None else grid_of(str(self.bathymetry), float(self.water_depth()))

    def sea_here(self):
        """The waves (:meth:`SeaState.sea`) in :meth:`water_depth`, the phase measured from the
        vessel's reference point (a MoorDyn file's origin)."""
        depth = self.water_depth()
        return self.sea(depth, depth, tuple(self.vessel_reference()[:2]), self.g)

    def ramp_time(self) -> float:
        """Seconds over which the vessel's motion is ramped in: ``ramp``, or one surge period."""
        return self.surge_period if self.ramp is None else self.ramp

    def vessel_reference(self) -> np.ndarray:
        """The vessel's reference point: ``reference``, the origin at the water line of a
        MoorDyn file, or the vessel points' centroid."""
        if self.reference is not None:
            return np.asarray(self.reference, dtype=float)
        if self.moordyn is not None:
            return np.array([0.0, 0.0, read_input_cached(self.moordyn).depth])
        vessel = [p["position"] for p in self.point_list() if p["vessel"]]
        return np.mean(vessel, axis=0) if vessel else np.zeros(3)

    def vessel_body(self) -> RigidMotion:
        """The vessel's six motions about :meth:`vessel_reference`: the CSV ``motion``, or the
        sinusoids of each degree of freedom, ramped in over :meth:`ramp_time`."""
        ref = self.vessel_reference()
        if self.motion is not None:
            return RigidMotion.from_csv(self.motion, ref, ramp=self.ramp_time())
        waves = [(0, self.surge_amplitude, self.surge_period), (1, self.sway_amplitude, self.sway_period),
                 (2, self.heave_amplitude, self.heave_period), (3, self.roll_amplitude, self.roll_period),
                 (4, self.pitch_amplitude, self.pitch_period), (5, self.yaw_amplitude, self.yaw_period)]
        return RigidMotion(ref, harmonics=[h for h in waves if h[1] != 0.0], ramp=self.ramp_time())

    def vessel_motion(self, base):
        """The motion of the vessel's point at ``base``: rigidly with the body."""
        return self.vessel_body().point(base)

    def _build_in_water(self, law=None) -> Model:
        """The network in water: each line with MoorDyn's line model on it (:func:`~cosserat_strings.problems.water.scene.loads_in_water`:
        seabed, drag relative to the current, axial damping, added mass) and its wet weight, a
        point with a mass as a point body (:func:`~cosserat_strings.problems.water.scene.point_bodies`), the vessel's
        points following its motion. The lines' law is tension-only, as MoorDyn's."""
        groups, loads, constraints, X, start, xi = self._scene(dynamic=True, law=SlackLinear() if law is None else law)
        return Model(X, groups, constraints=constraints, loads=loads, x0=start, xi=xi)

    def after_failures(self, applied):
        """``(points, lines, kept)`` of the network after the failures of indices ``applied``
        (:func:`~cosserat_strings.problems.water.failures.network_after`)."""
        return network_after(self.point_list(), self.line_list(), [self.failures[i] for i in applied])

    def rebuild(self, applied, build=True):
        """The model in water after the failures of indices ``applied``, and its layout
        ``(point_node, line_nodes)`` (``build=False``: the layout alone)."""
        points, lines, _ = self.after_failures(applied)
        where = layout(len(points), lines)
        if not build:
            return where
        groups, loads, constraints, X, start, xi = self._scene(True, SlackLinear(), (points, lines))
        return Model(X, groups, constraints=constraints, loads=loads, x0=start, xi=xi), where

    def events(self, model) -> list:
        """Each failure as an event of the run (:class:`~cosserat_strings.problems.water.failures.LineFailure`)."""
        lines = self.line_list()
        out = []
        for i, f in enumerate(self.failures):
            f = dict(f)
            ends = [(k, 0 if lines[k]["ends"][0] == f["point"] else -1) for k in f["lines"]]
            out.append(LineFailure(i, f, ends, self.rebuild))
        return out

    def stages(self, result):
        """For each recorded state, how many of the run's failures had happened by then, and
        the networks ``(points, lines, kept)`` after each count."""
        done = [r["failure"] for r in getattr(result, "events", ())]
        t = np.asarray(result.t if self.analysis == "dynamic" else [0.0])
        stage = np.searchsorted(np.asarray([r["t"] for r in getattr(result, "events", ())]), t, side="right")
        return stage, [self.after_failures(done[:n]) for n in range(len(done) + 1)]

    # -- solving --------------------------------------------------------------------------------
    def _weight_and_stiffest(self):
        lines = self.line_list()
        return sum(line["w"] * line["length"] for line in lines), max(line["EA"] for line in lines)

    def solve_static(self, model, callbacks=()):
        """Newton from the start, through :func:`~cosserat_strings.problems.water.statics.solve_stiff_lines`
        (the lines softened first where they are stiff against their weight); on a bathymetry
        grid, from the flat seabed to the grid's shape (:func:`~cosserat_strings.problems.water.bathymetry.solve_by_shape`)."""
        def solve(m):
            return solve_stiff_lines(m, lambda: m.x0, *self._weight_and_stiffest(), callbacks)

        grid = self.seabed_grid()
        return solve(model) if grid is None else solve_by_shape(solve, model, grid)

    def static_start(self, model):
        """The model at rest in its static equilibrium in water, the vessel at its mean position
        (each load as it acts at rest: the drag of the current on the lines at rest, no
        damping), with the linear law (the same in tension)."""
        return at_rest_in(model, self.solve_static(at_rest(self._build_in_water(law=Linear()))))

    dynamic_start = static_start

    # -- results --------------------------------------------------------------------------------
    def summary(self, result) -> dict:
        if self.analysis == "dynamic":
            return self._summary_in_time(result)
        model, x = result.model, result.x
        cf = result.contact_forces
        point_node, _ = self.layout()
        asm = model.assembler()
        pull = (asm.external_force(x, 0.0) - asm.internal_force(x)).reshape(x.shape)  # the lines on their supports
        seabeds = [ld for ld in model.loads if isinstance(ld, (Seabed, GridSeabed))]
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
            **({"vessel_stiffness": self.vessel_stiffness(result).tolist()} if self.stiffness else {}),
        }

    def vessel_stiffness(self, result) -> np.ndarray:
        """The 6 x 6 restoring stiffness of the moorings on the vessel about :meth:`vessel_reference`
        at the static equilibrium ``result`` (:func:`~cosserat_strings.problems.water.vessel.body_stiffness`):
        the converged tangent with the vessel's points set free, condensed onto them."""
        model, x = result.model, result.x
        point_node, _ = self.layout()
        points = self.point_list()
        vessel = [int(point_node[i]) for i, p in enumerate(points) if p["vessel"]]
        if not vessel:
            raise InputError("stiffness", True, "a network with vessel points (the stiffness is the vessel's)")
        anchors = [int(point_node[i]) for i, p in enumerate(points) if p["fixed"] and not p["vessel"]]
        loose = Model(model.X, model.groups, constraints=[Fixed(anchors)] if anchors else [], loads=model.loads,
                      x0=x, xi=model.xi)
        asm = loose.assembler()
        data = np.array(asm.internal_force_and_stiffness(x).stiffness)
        tangent = asm.external_tangent(x, 0.0)
        if tangent is not None:
            data = data - tangent
        residual = (asm.internal_force(x) - asm.external_force(x, 0.0))[loose.free]
        rows = [loose.eq[3 * n:3 * n + 3] for n in vessel]
        return body_stiffness(asm.csr(data), residual, rows, x[vessel], self.vessel_reference())

    def fairlead_ends(self) -> list:
        """``(line, end)`` of every line end at a vessel point (end 0: the line's first point)."""
        vessel = [p["vessel"] for p in self.point_list()]
        return [(k, e) for k, line in enumerate(self.line_list()) for e in range(2) if vessel[line["ends"][e]]]

    def _summary_in_time(self, result) -> dict:
        """The free points' paths and, at every line end on a vessel point, the tension history
        and its extremes after the ramp."""
        model = result.model
        asm = model.assembler()
        ends = self.fairlead_ends()
        T = np.empty((len(result.t), len(ends)))
        for r, t in enumerate(result.t):  # a loop over records, each a vectorised assembly
            cf = asm.contact_forces(result.x[r], result.acc[r], t, result.v[r])
            for c, (k, e) in enumerate(ends):
                T[r, c] = np.linalg.norm(cf[k][0, 0] if e == 0 else cf[k][-1, 1])
        t = np.asarray(result.t)
        after = t >= self.ramp_time()
        if not after.any():
            after = np.ones_like(t, dtype=bool)
        _, networks = self.stages(result)
        points, lines, kept = networks[-1]  # the states are in the last network's nodes
        point_node = layout(len(points), lines)[0]
        free = [i for i, p in enumerate(self.point_list()) if not p["fixed"]]
        failures = {"failures": [dict(r) for r in result.events]} if self.failures else {}
        return {**failures, "t": t.tolist(), "fairlead_ends": [list(end) for end in ends],
                "fairlead_tension": T.T.tolist(),
                "fairlead_tension_max": T[after].max(axis=0).tolist() if ends else [],
                "fairlead_tension_min": T[after].min(axis=0).tolist() if ends else [],
                "free_points": free, "paths": [np.asarray(result.x)[:, point_node[kept[i]]].tolist() for i in free],
                "after_ramp_s": float(self.ramp_time()), **wave_elevation(self.sea_here(), self.vessel_reference(), t)}

    # -- MoorDyn's files ------------------------------------------------------------------------
    def output_files(self, result, folder) -> list:
        """With a MoorDyn file that names OUTPUTS: ``folder/<stem>.out`` in MoorDyn-C's layout
        (:func:`~cosserat_strings.problems.water.moordyn.write_out`), one row per recorded state
        (a static run: one row at t = 0)."""
        if self.moordyn is None or not read_input_cached(self.moordyn).outputs:
            return []
        channels = read_input_cached(self.moordyn).outputs
        times, columns = self.moordyn_channels(result, channels)
        units = {c.name: c.units for c in channels}
        for r in getattr(result, "events", ()):  # FAIL<n>: 0 until the failure, then the tension it broke at
            name = f"FAIL{r['failure'] + 1}"
            columns[name], units[name] = np.where(times >= r["t"] - 1e-9, r["tension"], 0.0), "(N)"
        return [write_out(Path(folder) / (Path(self.moordyn).stem + ".out"), times, columns, units)]

    def moordyn_channels(self, result, channels):
        """``(times, {name: values})`` of MoorDyn output channels at every recorded state, in
        MoorDyn's frame (z from the water surface): ``FairTen#``/``AnchTen#`` the tension at a
        line's end B/A as MoorDyn-C gives it, the magnitude of the end node's net force without
        its inertia (the end segment's tension with the node's weight, buoyancy and fluid loads
        at its velocity; its mass and added mass times its acceleration left out);
        ``Point#PX..PZ`` a point's position; ``Point#FX..FZ`` the force of the lines on the
        point plus its own weight and buoyancy (a free point's net force less its inertia; at
        a fixed or vessel point, the pull of the lines on its support), each line's end node
        taken without its inertia too."""
        model = result.model
        asm = model.assembler()
        dynamic = self.analysis == "dynamic"
        times = np.asarray(result.t if dynamic else [0.0], dtype=float)
        xs = np.asarray(result.x) if dynamic else np.asarray(result.x)[None]
        ids = [pt["id"] for pt in read_input_cached(self.moordyn).points] if self.moordyn else \
            list(range(1, len(self.points) + 1))
        points = self.point_list()
        stage, networks = self.stages(result)
        final = networks[-1]
        point_node = layout(len(final[0]), final[1])[0]
        ends = [_ends_at_points(lines, kept, len(points)) for _, lines, kept in networks]
        surface = np.array([0.0, 0.0, read_input_cached(self.moordyn).depth if self.moordyn else 0.0])
        gone = {i: self.vessel_body().point(p["position"]).states(times)[0] if p["vessel"] else
                np.tile(p["position"], (times.size, 1)) for i, p in enumerate(points) if final[2][i] < 0}
        columns = {c.name: np.empty(times.size) for c in channels}
        for r, t in enumerate(times):  # a loop over records, each a vectorised assembly
            if dynamic:  # no acceleration: the end nodes' forces without their inertia, as MoorDyn's
                cf = asm.contact_forces(xs[r], np.zeros_like(xs[r]), t, result.v[r])
            else:
                cf = result.contact_forces
            on_point = np.zeros((len(points), 3))
            for k, (a, b) in enumerate(ends[stage[r]]):
                if a >= 0:
                    on_point[a] -= cf[k][0, 0]
                if b >= 0:
                    on_point[b] -= cf[k][-1, 1]
            for c in channels:
                if c.kind == "fairten":
                    value = np.linalg.norm(cf[c.index - 1][-1, 1])
                elif c.kind == "anchten":
                    value = np.linalg.norm(cf[c.index - 1][0, 0])
                else:
                    i = ids.index(c.index)
                    q = "XYZ".index(c.quantity[1])
                    if c.quantity[0] == "P":
                        at = gone[i][r] if i in gone else xs[r][point_node[final[2][i]]]
                        value = at[q] - surface[q]
                    else:
                        value = on_point[i, q] - (points[i]["weight"] if q == 2 else 0.0)  # its weight less buoyancy
                columns[c.name][r] = value
        return times, columns

    def export(self, path):
        """``cosserat run mooring-network --export FILE``: :meth:`moordyn_input` written to ``path``
        and, in waves, their components (:meth:`wave_components`) to ``wave_frequencies.txt``
        beside it, where MoorDyn reads them."""
        path = Path(path)
        sea = self.sea_here()
        try:
            path.write_text(self.moordyn_input())
            if sea is not None:
                (path.parent / "wave_frequencies.txt").write_text(self.wave_components(sea))
        except OSError as exc:
            raise InputError("--export", str(path), f"a file that can be written ({exc.strerror})") from None
        return path

    def wave_components(self, sea) -> str:
        """The sea as MoorDyn's ``WaveKin 7`` components: rows ``omega re im beta``, the phase
        moved from the vessel's reference point to MoorDyn's origin, a first row at omega 0."""
        x0, y0 = sea.origin
        phi = sea.phi + sea.k * (x0 * np.cos(sea.beta) + y0 * np.sin(sea.beta))
        rows = [(w, a * math.cos(f), a * math.sin(f), b) for w, a, f, b in zip(sea.omega, sea.A, phi, sea.beta)]
        if not rows or rows[0][0] != 0.0:
            rows.insert(0, (0.0, 0.0, 0.0, 0.0))
        return "".join(" ".join(repr(float(c)) for c in row) + "\n" for row in rows)

    def moordyn_input(self, depth: float | None = None) -> str:
        """This network as a MoorDyn v2 input file: each line its own line type, its points Fixed,
        Coupled (the vessel's) or Free (with their mass, volume, CdA, Ca; a point given only a net
        weight as a mass of that weight), z from the water surface at ``depth`` above the seabed
        (default: the file's WtrDpth, else the highest point), this problem's water options and
        the file's OUTPUTS. Read back (``moordyn=``), it runs to the same answer."""
        points, lines = self.point_list(), self.line_list()
        if depth is None:
            depth = read_input_cached(self.moordyn).depth if self.moordyn else max(p["position"][2] for p in points)
        kinds = [FIXED if p["fixed"] and not p["vessel"] else VESSEL if p["vessel"] else FREE for p in points]
        rows = []
        for p, kind in zip(points, kinds):
            mass, volume = p["mass"], p["volume"]
            if not mass and p["weight"]:  # a net weight alone: a mass of that weight, or a buoy's volume
                mass, volume = max(p["weight"], 0.0) / self.g, max(-p["weight"], 0.0) / (self.rho_water * self.g)
            rows.append({"attachment": kind, "position": p["position"] - np.array([0.0, 0.0, depth]), "mass": mass,
                         "volume": volume, "CdA": p["CdA"], "Ca": p["Ca"]})
        types = {f"type{k + 1}": {"diameter": ln["diameter"], "mass_per_length": ln["mass"], "EA": ln["EA"],
                                  "BA": ln["BA"], "Cdn": ln["Cdn"], "Can": ln["Can"], "Cdt": ln["Cdt"],
                                  "Cat": ln["Cat"]} for k, ln in enumerate(lines)}
        line_rows = [{"type": f"type{k + 1}", "ends": ln["ends"], "length": ln["length"], "n_segments": ln["n_elems"]}
                     for k, ln in enumerate(lines)]
        friction = {ln["CB"] for ln in lines}
        if len(friction) > 1:
            raise InputError("lines", "lines of different CB", "one seabed friction for every line (MoorDyn has one)")
        options = {"WtrDpth": float(depth), "g": float(self.g), "WtrDnsty": float(self.rho_water),
                   "kBot": float(self.kbot), "cBot": float(self.cbot), "FrictionCoefficient": float(friction.pop())}
        if self.sea_here() is not None:
            options["WaveKin"] = 7  # the components beside the file (:meth:`export` writes them)
        outputs = [c.name for c in read_input_cached(self.moordyn).outputs] if self.moordyn else []
        return input_text(f"{self.name}: written by cosserat-strings", types, rows, line_rows, options, outputs)

    def references(self, result):
        if self.analysis == "dynamic":
            return None, None
        return super().references(result)

    def exact(self) -> dict:
        """The free points where every line's closed-form pull and the points' weights balance
        (see the module docstring), the lines' end tensions and grounded lengths there; on a
        flat seabed only (raises :class:`SolverError` on a grid)."""
        if self.bathymetry is not None:
            raise SolverError("the closed-form catenaries lie on a flat seabed, not on a bathymetry grid")
        return closed_form_balance(self.point_list(), self.line_list())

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


