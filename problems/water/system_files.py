"""A mooring system's own file, MoorDyn's input or MoorPy's YAML, read once and made a network."""
from __future__ import annotations

import functools
from pathlib import Path

from ...framework.core.errors import InputError
from .line_types import checked_lines, checked_points
from .moordyn import FIXED, MOORDYN_DEFAULTS, VESSEL, MoorDynInput, read_input
from .moorpy_yaml import read_yaml


def read_input_cached(path) -> MoorDynInput:
    """:func:`~.moordyn.read_input` (a ``.yaml``/``.yml`` file: MoorPy's YAML, :func:`~.moorpy_yaml.read_yaml`),
    read once per state of the file (its path, size and modification time)."""
    p = Path(path)
    try:
        st = p.stat()
        key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    except OSError:
        key = (str(path), -1, -1)
    return _read_once(key, str(path))


@functools.lru_cache(maxsize=32)
def _read_once(key, path):
    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return read_yaml(path)
    return read_input(path)


def network_of(spec: MoorDynInput) -> dict:
    """The fields of a mooring network (points, lines, rho_water, g, kbot, cbot, the failures,
    the bathymetry of a SeafloorFile, and waves for WaveKin 7) that a MoorDyn
    input file gives, in the network's frame: z from the seabed (``z + WtrDpth``). A point
    below the seabed is refused, naming its line of the file."""
    depth = spec.depth
    points = []
    for pt in spec.points:
        x, y, z = pt["position"]
        if z + depth < -1e-9 * depth:
            raise InputError("moordyn", pt["where"], f"a point at or above the seabed (Z >= -WtrDpth = {-depth:g})")
        item = {"position": [x, y, max(z + depth, 0.0)]}
        if pt["attachment"] == FIXED:
            item["fixed"] = True
        elif pt["attachment"] == VESSEL:
            item["vessel"] = True
        else:
            item.update({k: pt[k] for k in ("mass", "volume", "CdA", "Ca")})
            if pt["mass"] == 0.0 and pt["volume"] == 0.0:
                item = {"position": item["position"], "weight": 0.0}
        points.append(item)
    friction = spec.options.get("friction", MOORDYN_DEFAULTS["friction"])
    lines = []
    for ln in spec.lines:
        t = spec.line_types[ln["type"]]
        lines.append({"ends": list(ln["ends"]), "length": ln["length"], "EA": t["EA"],
                      "mass_per_length": t["mass_per_length"], "diameter": t["diameter"], "BA": t["BA"],
                      "Cdn": t["Cdn"], "Cdt": t["Cdt"], "Can": t["Can"], "Cat": t["Cat"], "CB": friction,
                      **({} if ln["n_segments"] is None else {"n_points": ln["n_segments"]})})
    out = {"points": checked_points("points", points), "lines": checked_lines("lines", lines)}
    for key in ("rho_water", "g", "kbot", "cbot"):
        out[key] = spec.options.get(key, MOORDYN_DEFAULTS[key])
    if spec.failures:
        out["failures"] = spec.failures
    if "seafloor" in spec.options:  # MoorDyn-C's SeafloorFile: heights from the surface, as this file's
        out["bathymetry"] = spec.options["seafloor"]
    if spec.options.get("wavekin", 0) == 7:  # MoorDyn reads the components beside the input file
        out["waves"] = str(Path(spec.path).parent / "wave_frequencies.txt")
    return out


def moordyn_file(name, value):
    """a MoorDyn v2 input file (read now: one that cannot be read is refused, by line and column)"""
    if not isinstance(value, str):
        raise InputError(name, value, "the path of a MoorDyn v2 input file")
    read_input_cached(value)
    return value
