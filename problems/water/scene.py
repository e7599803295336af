"""The loads of mooring lines in a scene: the static seabed, MoorDyn's line and point models in water.

Each helper returns framework loads (and point-mass groups) for the groups it is given, so
that a mooring problem declares its lines and points and gets their environment from here.
"""
from __future__ import annotations

import numpy as np

from ...elements.point_mass import PointMass
from ...framework.core.errors import InputError
from ...framework.core.loads import Gravity
from .axial_damping import AxialDamping
from .hydrodynamics import (AddedMass, Buoyancy, EmergedBuoyancy, MorisonDrag, PointDrag, PointWaveInertia,
                            WaveInertia)
from .bathymetry import GridSeabed
from .seabed import Seabed, gradient


#: The seabed penalty's smoothing length, in units of the penetration under the line's weight.
SMOOTHING = 0.25


#: The same for the line in water: a node reaches the seabed moving, within a step, and Newton
#: needs the contact rounded over a few steps' travel (measured: 1x fails, 10x converges in
#: about 5 modified-Newton iterations a step). The rounded penalty's surface is raised so that a
#: line at rest sinks in as far as MoorDyn's linear one lets it (:func:`seabed_in_water`).
SMOOTHING_IN_WATER = 10.0
#: ... but never over more than this length (m): on a soft seabed (MoorDyn's kBot 1e5) ten
#: penetrations are a metre, and the rounded penalty's tail would carry the line's weight
#: along the touchdown; measured there, the fairlead tension at rest 5.8 % low with 10 w / k,
#: 0.2 % with 5 cm.
SMOOTHING_LENGTH_IN_WATER = 0.05


#: The sliding speed (m/s) below which the dynamic line's seabed friction fades linearly to zero.
SLIDING_SPEED = 0.01


def _rest(stiffness, e, w, slope, sink=0.0):
    """The height above a plane rising ``slope`` (a gradient) of a penalty surface on which a
    line of weight ``w`` per length rests ``sink`` (a normal depth) into the plane: the normal
    load there is ``w cos``, the surface is raised by the resting depth along the normal."""
    c = 1.0 / float(np.sqrt(1.0 + np.dot(slope, slope)))
    return (Seabed.resting_depth(stiffness, e, w * c) - sink * c) / c


def static_seabed(w, length, stiffness, friction, floor=0.0, groups=None, slope=None, bathymetry=None):
    """The seabed of a static line of wet weight ``w`` per length and ``length``: a penalty of
    stiffness ``stiffness w / length`` whose surface sits the penetration under the line's own
    weight above the seabed at ``floor``, so that a grounded line rests at the seabed's height
    (and an anchor on it carries its share of the seabed's reaction like every other grounded
    node); the penalty's error is then confined to the touchdown. ``friction = (CB,
    direction)``: MoorPy's ``CB``, fully mobilised against ``direction`` (anchor towards
    fairlead). ``slope``: the plane's gradient (rise per horizontal distance along x, y)
    through height ``floor`` at the origin. ``bathymetry``: a seabed on a grid
    (:class:`~.bathymetry.Bathymetry`) instead of the plane, without friction, its penalty
    lifted as the plane's."""
    friction, direction = friction
    k = stiffness * w / length
    e = SMOOTHING * w / k
    if bathymetry is not None:
        if friction:
            raise InputError("CB", friction, "0 on a seabed given as a grid (friction on a seabed that is not "
                             "level is not modelled in statics)")
        return GridSeabed(bathymetry, stiffness=k, smoothing=e, lift=_rest(k, e, w, np.zeros(2)), groups=groups)
    g = gradient(slope)
    return Seabed(z=floor + _rest(k, e, w, g), stiffness=k, friction=friction, direction=direction,
                  smoothing=e, level=floor, groups=groups, slope=g)


def seabed_in_water(level, stiffness, w, **options) -> Seabed:
    """MoorDyn's seabed at height ``level`` under a line of wet weight ``w`` per length: a penalty
    of ``stiffness`` per length, rounded over ``SMOOTHING_IN_WATER w / stiffness`` (at most
    ``SMOOTHING_LENGTH_IN_WATER``) for Newton, its
    surface raised so that the line at rest sinks in by ``w / stiffness``, as far as MoorDyn's
    linear penalty lets it: the line rests where MoorDyn's does on any ``kBot``, and the
    penetration measured from ``level`` is the penalty's true error. ``options``: the Seabed's
    damping, sliding friction, direction and groups."""
    e = min(SMOOTHING_IN_WATER * w / stiffness, SMOOTHING_LENGTH_IN_WATER)
    bathymetry = options.pop("bathymetry", None)
    if bathymetry is not None:
        options.pop("slope", None)
        options.pop("direction", None)
        return GridSeabed(bathymetry, stiffness=stiffness, smoothing=e, lift=_rest(stiffness, e, w, np.zeros(2),
                                                                                   sink=w / stiffness),
                          sliding_speed=SLIDING_SPEED, **options)
    g = gradient(options.pop("slope", None))
    c = 1.0 / float(np.sqrt(1.0 + g @ g))
    surface = level + _rest(stiffness, e, w, g, sink=w * c / stiffness)
    return Seabed(z=surface, stiffness=stiffness, smoothing=e, level=level, sliding_speed=SLIDING_SPEED, slope=g,
                  **options)


def loads_in_water(line, group, water, bed):
    """The loads of a line in water on its string group ``group``, MoorDyn's line model: a
    seabed at height ``level`` of stiffness ``kbot`` and damping ``cbot`` per unit area (times
    the diameter) with the regularised sliding friction ``sliding`` against ``direction``,
    Morison drag relative to the ``current`` and the ``waves`` (a :class:`~.waves.Sea`; with the
    waves' push on the line, :class:`~.hydrodynamics.WaveInertia`), the axial damping ``BA``
    and the added mass (``Can``, ``Cat``). ``line`` is a mapping with ``diameter``, ``wet_weight``,
    ``Cdn``, ``Cdt``, ``BA``, ``Can`` and ``Cat``; ``water`` one with ``rho`` and, where there
    are any, the ``current`` and the ``waves``; ``bed`` one with ``level``, ``kbot``, ``cbot``,
    ``sliding``, ``direction`` and, where the seabed is not level, its ``slope`` (a gradient) or
    its ``bathymetry`` (a grid, :class:`~.bathymetry.Bathymetry`: the seabed is then its
    :class:`~.bathymetry.GridSeabed`, the friction in its local tangent plane). (The wet weight
    itself is a body force the caller adds.)"""
    d, rho, waves = line["diameter"], water["rho"], water.get("waves")
    loads = [seabed_in_water(bed["level"], bed["kbot"] * d, line["wet_weight"], damping=bed["cbot"] * d,
                             sliding=bed["sliding"], direction=bed["direction"], groups=[group], slope=bed.get("slope"),
                             bathymetry=bed.get("bathymetry")),
             MorisonDrag(d, Cdn=line["Cdn"], Cdt=line["Cdt"], rho=rho, current=water.get("current"), groups=[group],
                         waves=waves)]
    loads += waves_on_line(d, waves, line["Can"], line["Cat"], rho, [group])
    if line["BA"] > 0.0:
        loads.append(AxialDamping(line["BA"], groups=[group]))
    if line["Can"] > 0.0 or line["Cat"] > 0.0:
        loads.append(AddedMass(d, Can=line["Can"], Cat=line["Cat"], rho=rho, groups=[group]))
    return loads


def waves_on_line(diameter, waves, Can, Cat, rho, groups) -> list:
    """The loads ``waves`` (a :class:`~.waves.Sea`, or None: none) put on a line of ``diameter``
    in the string groups ``groups`` beyond its drag: their push (:class:`~.hydrodynamics.WaveInertia`)
    and the buoyancy a trough leaves dry (:class:`~.hydrodynamics.EmergedBuoyancy`)."""
    if waves is None:
        return []
    return [WaveInertia(diameter, waves, Can=Can, Cat=Cat, rho=rho, groups=groups),
            EmergedBuoyancy(diameter, waves, rho=rho, g=waves.g, groups=groups)]


def point_bodies(points, first, dim, rho, g, dynamic, current=None, waves=None):
    """One point mass per point of ``points`` (mappings with its ``node``, ``mass``, ``volume``,
    ``CdA``, ``Ca``), groups ``first``, ``first + 1``, ..., and its loads: gravity and buoyancy;
    in water (``dynamic``) also its drag ``CdA`` relative to the ``current`` and its added mass
    ``Ca rho volume`` in its inertia, as MoorDyn's points; in ``waves``, their drag on the velocity
    relative to the water and their push on the point, ``(1 + Ca) rho volume a_w``."""
    groups, loads = [], []
    down = np.zeros(dim)
    down[-1] = -g
    for point in points:
        k = first + len(groups)
        added = point["Ca"] * rho * point["volume"] if dynamic else 0.0
        groups.append(PointMass([point["node"]], m=point["mass"], volume=point["volume"], added_mass=added))
        loads += [Gravity(down, groups=[k]), Buoyancy(rho, down, groups=[k])]
        if dynamic and point["CdA"] > 0.0:
            loads.append(PointDrag(point["CdA"], rho=rho, current=current, groups=[k], waves=waves))
        if dynamic and waves is not None and point["volume"] > 0.0:
            loads.append(PointWaveInertia(waves, rho=rho, groups=[k]))
    return groups, loads


def grounded_length(model, x, seabeds, strings, weights, points=()):
    """The length of line lying on the seabed at ``x`` and the seabed's total reaction: each
    node's force from ``seabeds`` over the wet weight per length of the line about it (its
    elements' halves, from the string groups ``strings`` of wet weights ``weights``: at a joint
    of two line types, their mean by length); a point body ``(node, net weight)`` in ``points``
    rests with its node's share of the line."""
    # each seabed's vertical force over cos^2 of its slope: the normal load at rest, w cos, seen vertically
    push = sum(ld.nodal_sum(model, x, 0.0)[:, -1] / ld.normal_z(x) ** 2 for ld in seabeds)
    span, weight = np.zeros(len(x)), np.zeros(len(x))
    for g, w in zip(strings, weights):
        half = 0.5 * np.asarray(g.D, dtype=float) * np.ones(g.n_elems)
        for end in range(2):
            np.add.at(span, g.conn[:, end], half)
            np.add.at(weight, g.conn[:, end], w * half)
    for node, W in points:
        weight[node] += W
    return float(np.sum(push * span / np.where(weight > 0, weight, 1.0))), float(np.sum(push))
