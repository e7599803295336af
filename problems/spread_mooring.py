"""Three mooring lines at 120 degrees meeting at a free buoy, in a current.

The anchors lie on a flat seabed (``z = 0``) at horizontal distance ``radius`` from the
centre, at 0, 120 and 240 degrees; the three lines, each of unstretched ``length`` and one
line type (MoorDyn's inputs: ``diameter``, ``mass_per_length``, ``EA``, ``BA``, ``Cdn``,
``Cdt``, ``Can``, ``Cat``), run from the anchors up to one buoy of mass ``buoy_mass`` and
displaced volume ``buoy_volume``, which the lines hold down. A uniform ``current`` flows
along ``+x``.

The scene is one string group whose connectivity is a tree: the buoy's node is shared by
the last element of every line (three elements meet there), and the buoy is a point mass
at that node with its volume, weighed by gravity and pushed up by the water's buoyancy. The nodes are numbered by their
distance from the buoy (the buoy first, then the three nodes one element away, and so on
to the anchors), so that every element joins nodes at most three apart and the free-dof
matrices stay banded (half-bandwidth 11) instead of coupling the buoy to every line. The loads are the framework's: the
wet weight, the seabed (MoorDyn's ``kBot``, ``cBot``), Morison drag relative to the
current, the added mass and the axial damping of the lines; the buoy's own drag
(``buoy_cda``, a :class:`~cosserat_strings.problems.water.hydrodynamics.PointDrag`) and added
mass (``buoy_ca`` of its displaced water: inertia, not weighed), as MoorDyn's points take them.

``analysis=static`` solves the equilibrium in the current (drag on the line at rest);
``analysis=dynamic`` starts from the equilibrium in still water and lets the buoy go with
the current switched on: the system swings downstream and, damped by the drag, settles to
the static equilibrium in the current. With ``buoy_offset``, the buoy starts held that far
along ``+x`` (the lines at rest in equilibrium with it there) and is let go: a free
oscillation, the case MoorDyn is held against (in still water).

:meth:`SpreadMooring.exact` (still water) is independent of the finite elements: by
symmetry the buoy rises straight up, to the height where the three lines' vertical pulls
(each the closed-form elastic catenary with the seabed,
:func:`~cosserat_strings.problems.water.catenaries.elastic_catenary`) carry its net buoyancy.
"""
from __future__ import annotations

import math

import attrs
import numpy as np

from ..elements.cosserat_string import CosseratString
from ..elements.point_mass import PointMass
from ..framework import BodyForce, Fixed, Gravity, Model, StaticSolver
from ..framework.core.roots import bracketed_root
from ..framework.core.errors import InputError, SolverError
from ..framework.core.validation import attrs_validator, integer, one_of, positive, real
from ..framework.meta.problem import Problem
from ..framework.meta.settings import RunSettings, TimeDependent
from ..materials.laws import Linear
from ..materials.tension_only import SlackLinear
from .water.axial_damping import AxialDamping
from .water.catenaries import elastic_catenary, equal_chords, inextensible_profile
from .water.hydrodynamics import AddedMass, Buoyancy, Current, MorisonDrag, PointDrag, PointWaveInertia
from .water.sea_state import SeaState, wave_elevation
from .water.scene import seabed_in_water, waves_on_line
from .water.statics import at_rest

#: The anchors' directions from the centre (degrees).
HEADINGS = (0.0, 120.0, 240.0)


@attrs.frozen
class SpreadMooring(Problem, SeaState, TimeDependent):
    """Three lines at 120 degrees from anchors on the seabed to a free buoy, in a current."""

    name = "spread-mooring"
    description = "three mooring lines at 120 deg meeting at a free buoy, in a current (statics, then dynamics)"
    #: The unit of each result key (SI).
    units = {"t": "s", "buoy_x": "m", "buoy_y": "m", "buoy_z": "m", "buoy_tension": "N", "anchor_tension": "N",
             "buoy_x_final": "m", "buoy_z_final": "m", "buoy_speed_final": "m/s", "wave_elevation": "m"}

    radius: float = attrs.field(default=400.0, validator=attrs_validator(positive))
    depth: float = attrs.field(default=200.0, validator=attrs_validator(positive))
    length: float = attrs.field(default=450.0, validator=attrs_validator(positive))
    n_points: int = attrs.field(default=20, validator=attrs_validator(integer, low=2))
    EA: float = attrs.field(default=5e7, validator=attrs_validator(positive))
    mass_per_length: float = attrs.field(default=28.4, validator=attrs_validator(positive))
    diameter: float = attrs.field(default=0.09, validator=attrs_validator(positive))
    BA: float = attrs.field(default=3e5, validator=attrs_validator(real, low=0.0))
    Cdn: float = attrs.field(default=1.2, validator=attrs_validator(real, low=0.0))
    Cdt: float = attrs.field(default=0.008, validator=attrs_validator(real, low=0.0))
    Can: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    Cat: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    buoy_mass: float = attrs.field(default=1e4, validator=attrs_validator(positive))
    buoy_volume: float = attrs.field(default=25.0, validator=attrs_validator(positive))
    buoy_cda: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    buoy_ca: float = attrs.field(default=0.0, validator=attrs_validator(real, low=0.0))
    current: float = attrs.field(default=0.5, validator=attrs_validator(real))
    buoy_offset: float = attrs.field(default=0.0, validator=attrs_validator(real))
    rho_water: float = attrs.field(default=1025.0, validator=attrs_validator(positive))
    g: float = attrs.field(default=9.81, validator=attrs_validator(positive))
    kbot: float = attrs.field(default=3.0e6, validator=attrs_validator(positive))
    cbot: float = attrs.field(default=3.0e5, validator=attrs_validator(real, low=0.0))
    alpha: float = attrs.field(default=1.0, validator=attrs_validator(real, low=0.0))
    analysis: str = attrs.field(default="static", validator=attrs_validator(one_of, options=("static", "dynamic")))
    dt: float | None = RunSettings.default("dt", 0.2)
    t_end: float = RunSettings.default("t_end", 300.0)
    record_every: int = RunSettings.default("record_every", 5)

    meanings = {
        "radius": "horizontal distance from the centre to each anchor",
        "depth": "water depth (the anchors are on the seabed, z = 0; the surface is at z = depth)",
        "length": "unstretched length of each line",
        "n_points": "segments per line",
        "EA": "axial stiffness of the lines (a force)",
        "mass_per_length": "mass per unit length of the lines",
        "diameter": "the lines' volume-equivalent diameter (buoyancy, drag, added mass)",
        "BA": "axial internal damping of the lines (N s)",
        "Cdn": "normal drag coefficient of the lines",
        "Cdt": "tangential drag coefficient of the lines (on pi diameter x length)",
        "Can": "normal added-mass coefficient of the lines",
        "Cat": "tangential added-mass coefficient of the lines",
        "buoy_mass": "the buoy's mass",
        "buoy_volume": "the buoy's displaced volume",
        "buoy_cda": "the buoy's drag coefficient times its area (m^2), on its velocity relative to the current",
        "buoy_ca": "the buoy's added-mass coefficient (of its displaced water's mass)",
        "current": "a uniform current along +x (a speed)",
        "buoy_offset": "dynamic: the buoy starts held this far along +x from its still-water equilibrium "
                       "(at the closed-form height; the lines at rest there), and is let go",
        "rho_water": "water density",
        "g": "gravitational acceleration",
        "kbot": "seabed stiffness per unit area (Pa/m), as MoorDyn's kBot",
        "cbot": "seabed damping per unit area (Pa s/m), as MoorDyn's cBot (dynamic)",
        "alpha": "director inertia y11 = alpha/12",
        "analysis": "static (the equilibrium in the current) or dynamic (released from the still-water "
                    "equilibrium into the current)",
        "integrator": "dynamic: time integrator (implicit Newmark: drag needs the step's own velocity)",
        "dt": "dynamic: time step",
        "t_end": "dynamic: end time of the run",
        "record_every": "dynamic: keep every k-th step in the result",
        "force": "dynamic: run even where the integrator's stability check refuses the step",
    }

    def __attrs_post_init__(self):
        if self.wet_weight() <= 0.0:
            raise InputError("mass_per_length", self.mass_per_length,
                             f"lines heavier than the water they displace (> {self._displaced():.6g} per length)")
        if self.net_buoyancy() <= 0.0:
            raise InputError("buoy_volume", self.buoy_volume,
                             f"a buoy that floats: rho_water buoy_volume > buoy_mass "
                             f"(volume > {self.buoy_mass / self.rho_water:.6g})")
        lift = 3.0 * self.wet_weight() * self.length
        if self.net_buoyancy() >= lift:
            raise InputError("buoy_volume", self.buoy_volume,
                             f"a net buoyancy below the lines' wet weight, {lift:.6g} (else the buoy surfaces)")
        if self.length <= self.radius:
            raise InputError("length", self.length, f"lines longer than the anchor radius {self.radius:g}")

    def in_time(self) -> bool:
        return self.analysis == "dynamic"

    # -- the scene ----------------------------------------------------------------------------
    def _displaced(self) -> float:
        return self.rho_water * math.pi * self.diameter**2 / 4.0

    def wet_weight(self) -> float:
        """The lines' weight less buoyancy per unit length."""
        return (self.mass_per_length - self._displaced()) * self.g

    def net_buoyancy(self) -> float:
        """The buoy's buoyancy less its weight."""
        return (self.rho_water * self.buoy_volume - self.buoy_mass) * self.g

    @property
    def buoy(self) -> int:
        """The buoy's node (the first)."""
        return 0

    def node(self, line: int, i) -> np.ndarray:
        """The node ``i`` elements from line ``line``'s anchor (``i = n_points``: the buoy):
        numbered by the distance from the buoy, three nodes a level."""
        level = self.n_points - np.asarray(i)
        return np.where(level == 0, 0, 1 + 3 * (level - 1) + line)

    def anchors(self) -> list[int]:
        return [int(self.node(k, 0)) for k in range(3)]

    def _connectivity(self) -> np.ndarray:
        """Line ``k``'s elements, anchor first: element ``k N + i`` joins its nodes ``i`` and ``i + 1``."""
        i = np.arange(self.n_points)
        return np.concatenate([np.stack([self.node(k, i), self.node(k, i + 1)], axis=1) for k in range(3)])

    def buoy_height_still(self) -> float:
        """The buoy's height in still water from the closed-form catenaries (see :meth:`exact`):
        the root of ``3 V_F(z) = B`` in ``z``, bracketed by stepping down from the taut height
        (below some height a line lies slack on the seabed and pulls nothing up)."""
        w, B = self.wet_weight(), self.net_buoyancy()

        def balance(z):
            return 3.0 * elastic_catenary(self.radius, z, self.length, self.EA, w, 0.0).VF - B

        hi = math.sqrt(self.length**2 - self.radius**2) * (1.0 + 0.5 * B / self.EA)  # taut: about the most it rises
        f_hi = balance(hi)
        for k in range(1, 64):
            lo = hi * (1.0 - k / 64.0)
            try:
                f_lo = balance(lo)
            except SolverError:
                break
            if f_lo * f_hi <= 0.0:
                return bracketed_root(balance, lo, hi, xtol=1e-12 * self.length)
            hi, f_hi = lo, f_lo
        raise InputError("buoy_volume", self.buoy_volume, "a buoy the three lines can hold below their taut height "
                         f"(net buoyancy {B:.6g} against the lines' pull)")

    def _positions(self, z_buoy) -> np.ndarray:
        """Each line on its inextensible catenary from the anchor up to a buoy at height ``z_buoy``
        on the axis, nodes at equal chords (the start of Newton)."""
        N = self.n_points
        X = np.zeros((3 * N + 1, 3))
        xs, zs = inextensible_profile(self.radius, z_buoy, self.length * (1.0 + 1e-4), 0.0)
        px, pz, _ = equal_chords(xs, zs, N)
        i = np.arange(N + 1)
        for k, heading in enumerate(np.radians(HEADINGS)):
            out = np.array([math.cos(heading), math.sin(heading)])
            X[self.node(k, i), :2] = (self.radius - px)[:, None] * out  # from the centre outwards
            X[self.node(k, i), 2] = pz
        X[self.buoy] = (0.0, 0.0, z_buoy)
        return X

    def arc_lengths(self) -> np.ndarray:
        """Each node's unstretched arc length from its line's anchor (the buoy's: ``length``)."""
        xi = np.empty(3 * self.n_points + 1)
        i = np.arange(self.n_points + 1)
        for k in range(3):
            xi[self.node(k, i)] = i * self.length / self.n_points
        return xi

    def build(self, law=None, current=True) -> Model:
        N, d = self.n_points, self.diameter
        start = self._positions(self.buoy_height_still())
        line = CosseratString(self._connectivity(), P=self.EA, rho0=self.mass_per_length, alpha=self.alpha,
                              material=(SlackLinear() if self.analysis == "dynamic" else Linear()) if law is None
                              else law, D=self.length / N)
        k = self.kbot * d
        w = self.wet_weight()
        seabed = seabed_in_water(0.0, k, w, damping=self.cbot * d if self.analysis == "dynamic" else 0.0)
        flow = Current([self.current, 0.0, 0.0]) if current and self.current else None
        sea = self.sea_here() if self.analysis == "dynamic" else None
        down = [0.0, 0.0, -self.g]
        loads = [BodyForce([0.0, 0.0, -w], groups=[0]), Gravity(down, groups=[1]),
                 Buoyancy(self.rho_water, down, groups=[1]), seabed,
                 MorisonDrag(d, Cdn=self.Cdn, Cdt=self.Cdt, rho=self.rho_water, current=flow, waves=sea),
                 AddedMass(d, Can=self.Can, Cat=self.Cat, rho=self.rho_water)]
        loads += waves_on_line(d, sea, self.Can, self.Cat, self.rho_water, [0])
        if sea is not None:  # the waves' push on the buoy
            loads.append(PointWaveInertia(sea, rho=self.rho_water, groups=[1]))
        if self.BA > 0.0:
            loads.append(AxialDamping(self.BA))
        if self.buoy_cda > 0.0:
            loads.append(PointDrag(self.buoy_cda, rho=self.rho_water, current=flow, waves=sea))
        buoy = PointMass([self.buoy], m=self.buoy_mass, volume=self.buoy_volume,
                         added_mass=self.buoy_ca * self.rho_water * self.buoy_volume)
        return Model(start, [line, buoy], constraints=[Fixed(self.anchors())],
                     loads=loads, x0=start, xi=self.arc_lengths())

    def sea_here(self):
        """The waves (:meth:`SeaState.sea`): the mean water level at ``depth`` over the seabed, the
        phase measured from the centre above the anchors."""
        return self.sea(self.depth, self.depth, (0.0, 0.0), self.g)

    # -- solving --------------------------------------------------------------------------------
    def _equilibrium(self, current: bool, held=None):
        """The static equilibrium (the linear law, each load as it acts at rest), in the current or
        not; with the buoy ``held`` at a position (its net buoyancy then taken by the hold)."""
        static = self.with_settings(analysis="static").build(current=current)
        static = at_rest(static)
        if held is not None:
            X = static.X.copy()
            X[self.buoy] = held
            static = Model(X, static.groups, constraints=[Fixed(self.anchors() + [self.buoy])], loads=static.loads,
                           x0=self._positions(held[2]) + np.where(np.arange(3) == 0, held[0], 0.0)
                           * (np.arange(len(X)) == self.buoy)[:, None], xi=static.xi)
        res = StaticSolver(static).solve()
        if res.flags:
            raise SolverError("the static equilibrium is flagged (" + "; ".join(res.flags) + ")")
        if res.x[self.buoy, 2] >= self.depth:
            raise SolverError(f"the buoy surfaces (its equilibrium height {res.x[self.buoy, 2]:.6g} is above the "
                              f"water depth {self.depth:g})")
        return res

    def solve_static(self, model, callbacks=()):
        return self._equilibrium(current=True)

    def dynamic_start(self, model):
        """The model at rest where the dynamic run starts: the still-water equilibrium, or with
        ``buoy_offset`` the equilibrium with the buoy held at the offset from the closed-form
        still-water height."""
        if self.buoy_offset:
            still = self._equilibrium(current=False, held=(self.buoy_offset, 0.0, self.buoy_height_still()))
        else:
            still = self._equilibrium(current=False)
        return model.with_state(x0=still.x, v0=np.zeros_like(still.x))

    # -- results --------------------------------------------------------------------------------
    def _end_tensions(self, model, x, acc, t, v=None):
        """The tension at each line's buoy end and anchor end."""
        cf = model.assembler().contact_forces(x, acc, t, v)[0]
        N = self.n_points
        buoy = [float(np.linalg.norm(cf[(k + 1) * N - 1, 1])) for k in range(3)]
        anchor = [float(np.linalg.norm(cf[k * N, 0])) for k in range(3)]
        return buoy, anchor

    def summary(self, result) -> dict:
        model = result.model
        if self.analysis == "static":
            buoy, anchor = self._end_tensions(model, result.x, np.zeros_like(result.x), 0.0)
            return {"buoy_x": float(result.x[self.buoy, 0]), "buoy_y": float(result.x[self.buoy, 1]),
                    "buoy_z": float(result.x[self.buoy, 2]), "buoy_tension": buoy, "anchor_tension": anchor}
        pos = np.asarray(result.x)[:, self.buoy]
        return {"t": np.asarray(result.t).tolist(), "buoy_x": pos[:, 0].tolist(), "buoy_y": pos[:, 1].tolist(),
                "buoy_z": pos[:, 2].tolist(), "buoy_x_final": float(pos[-1, 0]), "buoy_z_final": float(pos[-1, 2]),
                "buoy_speed_final": float(np.linalg.norm(np.asarray(result.v)[-1, self.buoy])),
                **wave_elevation(self.sea_here(), (0.0, 0.0), np.asarray(result.t))}

    def exact(self) -> dict | None:
        """Still water only: the buoy on the axis at :meth:`buoy_height_still`, each line the
        elastic catenary with the seabed from its anchor (its tension at the buoy)."""
        if self.analysis == "dynamic" or self.current:
            return None
        z = self.buoy_height_still()
        sol = elastic_catenary(self.radius, z, self.length, self.EA, self.wet_weight(), 0.0)
        T = float(math.hypot(sol.H, sol.VF))
        return {"buoy_x": 0.0, "buoy_y": 0.0, "buoy_z": z, "buoy_tension": [T] * 3}

    def errors(self, summary, exact, reduced):
        if exact is None:
            return {}
        return {"buoy_z": abs(summary["buoy_z"] - exact["buoy_z"]) / self.depth,
                "buoy_offset": math.hypot(summary["buoy_x"], summary["buoy_y"]) / self.depth,
                "buoy_tension": max(abs(a - b) / b for a, b in zip(summary["buoy_tension"], exact["buoy_tension"]))}
