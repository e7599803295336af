"""MoorPy's YAML description of a mooring system, read into the same record as a MoorDyn file.

The keys read are MoorPy's (``System.parseYAML``): ``water_depth``, ``rho`` (or
``water_density``), ``g``; ``line_types`` (``name``, ``diameter``, ``mass_density``,
``stiffness`` and optionally ``transverse_drag``, ``tangential_drag``,
``transverse_added_mass``, ``tangential_added_mass``); ``points`` (``name``, ``type``:
anchor/fixed, vessel/fairlead/coupled, or connection/free; ``location`` [x, y, z] from the
water surface, negative down; optionally ``mass``, ``volume``); ``lines`` (``endA``, ``endB``
by point name, ``type``, ``length``, optionally ``NumSegs``). A line without ``NumSegs`` takes
the network's share by length. Bodies and rods are refused, as in a MoorDyn file; so is a key
this reader does not know, naming where it is.
"""
from __future__ import annotations

from pathlib import Path

from ...framework.core.errors import InputError
from .moordyn import FIXED, FREE, MOORDYN_DEFAULTS, VESSEL, MoorDynInput

TYPES = {"anchor": FIXED, "fixed": FIXED, "fix": FIXED, "vessel": VESSEL, "fairlead": VESSEL, "coupled": VESSEL,
         "connection": FREE, "connect": FREE, "free": FREE, "point": FREE}
LINE_TYPE_KEYS = {"name", "diameter", "mass_density", "stiffness", "transverse_drag", "tangential_drag",
                  "transverse_added_mass", "tangential_added_mass", "breaking_load", "cost"}
POINT_KEYS = {"name", "type", "location", "mass", "volume", "CdA", "Ca"}
LINE_KEYS = {"name", "endA", "endB", "type", "length", "NumSegs"}
TOP_KEYS = {"water_depth", "rho", "water_density", "g", "line_types", "points", "lines", "name", "type"}


def _number(path, where, value, low=None):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError("moorpy", f"{path}: {where} = {value!r}", "a number") from None
    if low is not None and x < low:
        raise InputError("moorpy", f"{path}: {where} = {value!r}", f"a number >= {low:g}")
    return x


def _entries(path, data, key, keys):
    items = data.get(key)
    if not isinstance(items, list) or not items:
        raise InputError("moorpy", f"{path}: {key}", f"a list of {key} (mappings of {', '.join(sorted(keys))})")
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise InputError("moorpy", f"{path}: {key}[{k}] = {item!r}", "a mapping")
        bad = sorted(set(item) - keys)
        if bad:
            raise InputError("moorpy", f"{path}: {key}[{k}].{bad[0]}", "one of " + ", ".join(sorted(keys)))
    return items


def read_yaml(path) -> MoorDynInput:
    """Read MoorPy's YAML description (see the module docstring); raises :class:`InputError`
    naming the file and the entry of anything it cannot take."""
    p = Path(path)
    if not p.is_file():
        raise InputError("moorpy", str(path), "a MoorPy YAML file (a path to an existing file)")
    try:
        import yaml
    except ImportError:  # pragma: no cover - pyyaml comes with the peers and dask extras
        raise InputError("moorpy", str(path), "pyyaml installed (pip install pyyaml) to read YAML") from None
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "its syntax"
        raise InputError("moorpy", f"{p}, {where}", f"valid YAML ({getattr(exc, 'problem', exc)})") from None
    if not isinstance(data, dict):
        raise InputError("moorpy", str(p), "a YAML mapping of water_depth, line_types, points and lines")
    for key in ("bodies", "rods", "rod_types"):
        if data.get(key):
            raise InputError("moorpy", f"{p}: {key}", "a file without bodies or rods (this project models lines, "
                                                    "points and a vessel)")
    bad = sorted(set(data) - TOP_KEYS - {"bodies", "rods", "rod_types"})
    if bad:
        raise InputError("moorpy", f"{p}: {bad[0]}", "one of " + ", ".join(sorted(TOP_KEYS)))
    if "water_depth" not in data:
        raise InputError("moorpy", f"{p}: water_depth", "the water depth (a number > 0)")
    options = {"depth": _number(p, "water_depth", data["water_depth"], low=0.0),
               "rho_water": _number(p, "rho", data.get("rho", data.get("water_density", MOORDYN_DEFAULTS["rho_water"]))),
               "g": _number(p, "g", data.get("g", 9.81))}
    types = {}
    for k, t in enumerate(_entries(p, data, "line_types", LINE_TYPE_KEYS)):
        where = f"line_types[{k}]"
        for key in ("name", "diameter", "mass_density", "stiffness"):
            if key not in t:
                raise InputError("moorpy", f"{p}: {where}", f"a line type with its {key}")
        types[str(t["name"])] = {
            "diameter": _number(p, f"{where}.diameter", t["diameter"], low=0.0),
            "mass_per_length": _number(p, f"{where}.mass_density", t["mass_density"], low=0.0),
            "EA": _number(p, f"{where}.stiffness", t["stiffness"], low=0.0), "BA": 0.0,
            "Cdn": _number(p, f"{where}.transverse_drag", t.get("transverse_drag", 0.0), low=0.0),
            "Cdt": _number(p, f"{where}.tangential_drag", t.get("tangential_drag", 0.0), low=0.0),
            "Can": _number(p, f"{where}.transverse_added_mass", t.get("transverse_added_mass", 0.0), low=0.0),
            "Cat": _number(p, f"{where}.tangential_added_mass", t.get("tangential_added_mass", 0.0), low=0.0),
            "where": f"{p}: {where}"}
    points, names = [], []
    for k, pt in enumerate(_entries(p, data, "points", POINT_KEYS)):
        where = f"points[{k}]"
        kind = str(pt.get("type", "")).lower()
        if kind.startswith("body"):
            raise InputError("moorpy", f"{p}: {where}.type = {pt.get('type')!r}",
                             "anchor/fixed, vessel/fairlead or connection/free (points on bodies are not modelled)")
        if kind not in TYPES:
            raise InputError("moorpy", f"{p}: {where}.type = {pt.get('type')!r}", "one of " + ", ".join(TYPES))
        loc = pt.get("location")
        if not isinstance(loc, (list, tuple)) or len(loc) != 3:
            raise InputError("moorpy", f"{p}: {where}.location = {loc!r}", "[x, y, z] (z from the surface, down < 0)")
        names.append(str(pt.get("name", k + 1)))
        points.append({"id": k + 1, "attachment": TYPES[kind],
                       "position": tuple(_number(p, f"{where}.location", c) for c in loc),
                       "mass": _number(p, f"{where}.mass", pt.get("mass", 0.0), low=0.0),
                       "volume": _number(p, f"{where}.volume", pt.get("volume", 0.0), low=0.0),
                       "CdA": _number(p, f"{where}.CdA", pt.get("CdA", 0.0), low=0.0),
                       "Ca": _number(p, f"{where}.Ca", pt.get("Ca", 0.0), low=0.0), "where": f"{p}: {where}"})
    lines = []
    for k, ln in enumerate(_entries(p, data, "lines", LINE_KEYS)):
        where = f"lines[{k}]"
        ends = []
        for key in ("endA", "endB"):
            if str(ln.get(key)) not in names:
                raise InputError("moorpy", f"{p}: {where}.{key} = {ln.get(key)!r}",
                                 "the name of a point (" + ", ".join(names) + ")")
            ends.append(names.index(str(ln[key])))
        if str(ln.get("type")) not in types:
            raise InputError("moorpy", f"{p}: {where}.type = {ln.get('type')!r}",
                             "a line type of line_types (" + ", ".join(types) + ")")
        segs = ln.get("NumSegs")
        lines.append({"id": k + 1, "type": str(ln["type"]), "ends": tuple(ends),
                      "length": _number(p, f"{where}.length", ln.get("length"), low=0.0),
                      "n_segments": None if segs is None else int(_number(p, f"{where}.NumSegs", segs, low=1)),
                      "where": f"{p}: {where}"})
    return MoorDynInput(str(p), types, tuple(points), tuple(lines), options, ())
