"""Line types and the schema of mooring inputs, checked at the boundary.

A line's segments and the points at their joints (MoorDyn's line types and points), and a
network's points and lines (MoorPy's and MoorDyn's): each a sequence of mappings whose keys
and values are checked where they enter, and stored as tuples of sorted ``(key, value)``
pairs so that a problem holding them stays a frozen, hashable record.
"""
from __future__ import annotations

import math

from ...framework.core.errors import InputError
from ...framework.core.validation import boolean, finite_array, integer, positive, real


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


def checked_segments(name, value):
    """line segments, anchor first: mappings with a length and any of the line's properties"""
    out = checked_mappings(name, value, SEGMENT_KEYS, "[{'length': 100, 'w': 1000}, ...]", _segment_value)
    if out is not None and len(out) < 1:
        raise InputError(name, value, "at least one segment")
    return out


JUNCTION_KEYS = ("mass", "volume", "CdA", "Ca")


def checked_junctions(name, value):
    """points at the joints of the segments, anchor first: each None or a mapping with a mass
    and any of volume, CdA, Ca"""
    return checked_mappings(name, value, JUNCTION_KEYS, "[None, {'mass': 5000, 'volume': 0.6}] (one entry per joint)",
                     lambda label, key, v: positive(label, v) if key == "mass" else real(label, v, low=0.0),
                     blanks=True)


def damping_from_ratio(BA, segment_length, EA, mass) -> float:
    """``BA`` as a tension per unit strain rate: ``BA >= 0`` as given; ``BA < 0`` a damping ratio
    ``-BA`` of a segment's axial mode, ``-BA segment_length sqrt(EA mass)``, as MoorDyn sets it."""
    return BA if BA >= 0.0 else -BA * segment_length * math.sqrt(EA * mass)


def motion_csv(name, value):
    """a CSV file of fairlead offsets (rows t, x, y, z)"""
    if not isinstance(value, str) or not value.lower().endswith(".csv"):
        raise InputError(name, value, "a CSV file of fairlead offsets: rows t, x, y, z")
    return value


POINT_KEYS = ("position", "fixed", "weight", "vessel", "mass", "volume", "CdA", "Ca")


LINE_KEYS = ("ends", "length", "EA", "w", "n_points", "CB", "mass_per_length", "diameter", "BA", "Cdn", "Cdt", "Can",
             "Cat")


#: A line's water properties where it does not give them (MoorDyn's usual ones, as mooring-line's).
LINE_DEFAULTS = {"diameter": 0.09, "BA": 0.0, "Cdn": 1.2, "Cdt": 0.008, "Can": 1.0, "Cat": 0.0}


def _point_value(label, key, v):
    if key == "position":
        p = finite_array(label, v, ndim=1)
        if p.size != 3 or p[2] < 0.0:
            raise InputError(label, list(p), "[x, y, z] with z >= 0 (the seabed is z = 0)")
    elif key in ("fixed", "vessel"):
        boolean(label, v)
    elif key == "weight":
        real(label, v)
    else:
        real(label, v, low=0.0)


def _line_value(label, key, v):
    if key == "ends":
        if not hasattr(v, "__len__") or len(v) != 2:
            raise InputError(label, v, "two point indices [i, j]")
        for end in v:
            integer(label, end, low=0)
    elif key == "n_points":
        integer(label, v, low=1)
    elif key in ("CB", "Cdn", "Cdt", "Can", "Cat"):
        real(label, v, low=0.0)
    elif key == "BA":
        real(label, v)
    else:
        positive(label, v)


def checked_points(name, value):
    """the network's points: mappings with a position [x, y, z] and any of fixed, vessel, weight,
    mass, volume, CdA, Ca"""
    out = checked_mappings(name, value, POINT_KEYS, "[{'position': [0, 0, 0], 'fixed': True}, ...]", _point_value)
    return None if out is None else tuple(tuple((k, tuple(v) if k == "position" else v) for k, v in p) for p in out)


def checked_lines(name, value):
    """the network's lines: mappings with ends [i, j], length, EA, w (or mass_per_length) and any
    of n_points, CB, diameter, BA, Cdn, Cdt, Can, Cat"""
    out = checked_mappings(name, value, LINE_KEYS, "[{'ends': [0, 1], 'length': 450, 'EA': 7.5e8, 'w': 200}, ...]",
                    _line_value)
    if out is None:
        return None
    for k, line in enumerate(out):
        missing = [key for key in ("length", "EA") if key not in dict(line)]
        if "w" not in dict(line) and "mass_per_length" not in dict(line):
            missing.append("w (or mass_per_length)")
        if missing:
            raise InputError(f"{name}[{k}]", dict(line), f"a line with its {', '.join(missing)}")
    return tuple(tuple((key, tuple(v) if key == "ends" else v) for key, v in line) for line in out)


def body_motion_csv(name, value):
    """a CSV file of a vessel's motion (rows t, x, y, z, roll, pitch, yaw)"""
    if not isinstance(value, str) or not value.lower().endswith(".csv"):
        raise InputError(name, value, "a CSV file of the vessel's motion: rows t, x, y, z, roll, pitch, yaw (m, deg)")
    return value



def checked_point(name, value):
    """a point [x, y, z]: three finite numbers"""
    return tuple(float(c) for c in finite_array(name, value, shape=(3,)))
