"""MoorDyn's files: the v2 input file read and written, the main ``.out`` file written.

**Input.** A line holding ``---`` and a keyword (case-insensitive) starts a section; a table
skips its two header rows (names, units); ``#`` starts a comment. The sections read are
``LINE TYPES`` (``LINE DICTIONARY``), ``POINTS`` (``POINT LIST``, ``POINT PROPERTIES``,
``CONNECTION PROPERTIES``, ``NODE PROPERTIES``), ``LINES`` (``LINE LIST``, ``LINE PROPERTIES``),
``OPTIONS`` (``value key`` rows), ``OUTPUTS`` (channel names, to a ``---`` or ``END`` line) and
MoorDyn-F's ``FAILURE`` (``FailureID Point Line(s) FailTime FailTen``: the lines, by ID and
separated by commas, released from the point at FailTime or at FailTen, 0 for none).
MoorDyn measures z from the water surface, negative down, with the seabed at ``-WtrDpth``.
What this project does not model is refused, naming the file, the line and the column:
rods, 6-DOF bodies (a point attached to a body), a bending stiffness ``EI``, wave and current
kinematics, a non-linear ``EA`` table, and any option it does not know; so is a malformed row.

**Output.** :func:`write_out` writes MoorDyn-C's main output file: a ``Time`` column and one
column per channel, named as typed, a units row, ``Time`` in fixed notation with four
decimals (width 10) and the channels in scientific notation with seven (width 20).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import attrs
import numpy as np

from ...framework.core.errors import InputError

LINE_TYPE_COLUMNS = ("Name", "Diam", "Mass/m", "EA", "BA/-zeta", "EI", "Cd", "Ca", "CdAx", "CaAx")
POINT_COLUMNS = ("ID", "Attachment", "X", "Y", "Z", "Mass", "Volume", "CdA", "Ca")
LINE_COLUMNS = ("ID", "LineType", "AttachA", "AttachB", "UnstrLen", "NumSegs", "Outputs")
FAILURE_COLUMNS = ("FailureID", "Point", "Line(s)", "FailTime", "FailTen")

SECTIONS = {
    "line types": ("LINE TYPES", "LINE DICTIONARY"),
    "points": ("POINTS", "POINT LIST", "POINT PROPERTIES", "CONNECTION PROPERTIES", "NODE PROPERTIES"),
    "lines": ("LINES", "LINE LIST", "LINE PROPERTIES"),
    "options": ("OPTIONS",),
    "outputs": ("OUTPUTS", "OUTPUT"),
    "failures": ("FAILURE",),
}
#: Sections of MoorDyn that this project does not model: refused where they hold rows.
REFUSED_SECTIONS = {"RODS": "rods", "ROD LIST": "rods", "ROD PROPERTIES": "rods", "ROD TYPES": "rods",
                    "ROD DICTIONARY": "rods", "BODIES": "6-DOF bodies", "BODY LIST": "6-DOF bodies",
                    "BODY PROPERTIES": "6-DOF bodies",
                    "EXTERNAL LOADS": "external loads"}

#: Column names that only MoorDyn v1's tables have (its line dictionary, node and line properties).
V1_COLUMNS = {"NODEANCH", "NODEFAIR", "MASSDENINAIR", "MASSDEN", "NODE", "CAN", "CAT", "CDN", "CDT", "FLAGS/OUTPUTS"}
V1_SECTIONS = {"line types": LINE_TYPE_COLUMNS, "points": POINT_COLUMNS, "lines": LINE_COLUMNS}

FIXED, VESSEL, FREE = "fixed", "vessel", "free"
ATTACHMENTS = {"FIXED": FIXED, "FIX": FIXED, "ANCHOR": FIXED, "VESSEL": VESSEL, "VES": VESSEL, "COUPLED": VESSEL,
               "CPLD": VESSEL, "FAIRLEAD": VESSEL, "FREE": FREE, "POINT": FREE, "CONNECT": FREE, "CON": FREE}

#: Options and what they become here (MoorDyn's names, lower case).
OPTIONS = {"g": "g", "gravity": "g", "rho": "rho_water", "wtrdnsty": "rho_water", "wtrdpth": "depth",
           "kbot": "kbot", "kb": "kbot", "cbot": "cbot", "cb": "cbot", "frictioncoefficient": "friction",
           "dtm": "dtM", "dt": "dtM", "dtout": "dtOut"}
#: Options that steer only how MoorDyn itself finds its start, logs or integrates: read and set
#: aside (this project starts from a Newton static solve and integrates implicitly).
ASIDE = {"writelog", "tscheme", "cfl", "dtic", "icdt", "tmaxic", "ictmax", "cdscaleic", "icdfac", "threshic",
         "icthresh", "gendynamicic", "icgendynamic", "fileic", "icfile", "dtwave", "writeunits", "fricdamp",
         "statdynfricscale", "disableoutput", "disableouttime", "unifycurrentgrid", "inertialf", "inertialf_rampt"}
#: Options that would ask for physics this project does not model where they are not zero.
ZERO_ONLY = {"currents": "current kinematics"}
#: The values of WaveKin read here: still water, and the sum of the components in
#: ``wave_frequencies.txt`` beside the input file, evaluated at the nodes.
WAVEKIN = {0: "still water", 7: "the components of wave_frequencies.txt beside the input file"}

#: MoorDyn's own values of the options a file may leave out.
MOORDYN_DEFAULTS = {"g": 9.80665, "rho_water": 1025.0, "kbot": 3.0e6, "cbot": 3.0e5, "friction": 0.0}

CHANNEL = re.compile(r"^(FAIRTEN|ANCHTEN)(\d+)$|^(POINT|P|CON|CONNECT)(\d+)(PX|PY|PZ|FX|FY|FZ)$", re.IGNORECASE)
UNITS = {"TEN": "N", "PX": "m", "PY": "m", "PZ": "m", "FX": "N", "FY": "N", "FZ": "N"}


@attrs.frozen
class Channel:
    """One output channel: ``name`` as typed; ``kind`` ``fairten``/``anchten`` (of line ``index``,
    1-based) or ``point`` (of point ``index``) with ``quantity`` PX..FZ."""

    name: str
    kind: str
    index: int
    quantity: str

    @property
    def units(self) -> str:
        return UNITS["TEN" if self.kind != "point" else self.quantity]


@attrs.frozen
class MoorDynInput:
    """A MoorDyn v2 input file as read: ``line_types`` by name, ``points`` and ``lines`` in file
    order (ids as given), ``options`` (this project's names), ``outputs`` (channels)."""

    path: str
    line_types: dict
    points: tuple
    lines: tuple
    options: dict
    outputs: tuple
    aside: tuple = ()
    #: MoorDyn-F's FAILURE rows: mappings with ``point`` and ``lines`` (indices into
    #: ``points`` and ``lines``), ``time`` (s) and ``tension`` (N), 0 for a trigger not set.
    failures: tuple = ()

    @property
    def depth(self) -> float:
        return self.options["depth"]


def _where(path, k, col, text):
    return f"{path}, line {k + 1}, column {col + 1}: {text.strip()!r}"


def _fields(line: str):
    """The whitespace-separated fields of a row and the column each starts at (a ``#`` ends it)."""
    body = line.split("#", 1)[0]
    return [(m.group(), m.start()) for m in re.finditer(r"\S+", body)]


def _number(path, k, line, field, what, low=None):
    text, col = field
    try:
        value = float(text)
    except ValueError:
        raise InputError("moordyn", _where(path, k, col, line), f"a number for {what}") from None
    if not math.isfinite(value) or (low is not None and value < low):
        raise InputError("moordyn", _where(path, k, col, line),
                         f"a finite number for {what}" + ("" if low is None else f" >= {low:g}"))
    return value


def _section_of(line: str):
    """The section a ``---`` line starts, ``("refused", what)`` for a section this project
    does not model, or None for a divider that names none."""
    if "---" not in line:
        return None
    upper = line.upper()
    for name, keys in SECTIONS.items():
        for key in keys:
            if re.search(r"(^|[^A-Z])" + key + r"($|[^A-Z])", upper) and not (name == "lines" and "LINE TYPES" in upper):
                return name
    for key, what in REFUSED_SECTIONS.items():
        if key in upper:
            return ("refused", what)
    return "other"


def read_input(path) -> MoorDynInput:
    """Read a MoorDyn v2 input file (see the module docstring); raises :class:`InputError`
    naming the file, the line and the column of anything it cannot take."""
    p = Path(path)
    if not p.is_file():
        raise InputError("moordyn", str(path), "a MoorDyn v2 input file (a path to an existing file)")
    text = p.read_text(encoding="utf-8", errors="replace").splitlines()
    rows = {name: [] for name in SECTIONS}
    section, skip = None, 0
    for k, line in enumerate(text):
        found = _section_of(line)
        if found is not None:
            section = found
            skip = 0 if found in ("options", "outputs") else 2
            continue
        if section is None or section == "other":
            continue
        if skip:
            if skip == 2:
                v1 = [name for name, col in _fields(line) if name.upper() in V1_COLUMNS]
                if v1 and section in V1_SECTIONS:
                    raise InputError("moordyn", _where(p, k, _fields(line)[0][1], line),
                                     f"a MoorDyn v2 file: this header names MoorDyn v1's columns ({', '.join(v1)}); "
                                     f"v2's {section} are " + " ".join(V1_SECTIONS[section]))
            skip -= 1
            continue
        fields = _fields(line)
        if not fields:
            continue
        if isinstance(section, tuple):
            raise InputError("moordyn", _where(p, k, fields[0][1], line),
                             f"a file without {section[1]} (this project models lines, points and a vessel; "
                             "remove the section or model it otherwise)")
        if section == "outputs" and fields[0][0].upper() == "END":
            section = "other"
            continue
        rows[section].append((k, line, fields))
    types = {}
    for k, line, f in rows["line types"]:
        _enough(p, k, line, f, LINE_TYPE_COLUMNS, "a line type")
        if not _is_number(f[3][0]):
            raise InputError("moordyn", _where(p, k, f[3][1], line),
                             "a number for EA (a non-linear EA table is not read: give its linear EA)")
        diam, mass, EA = (_number(p, k, line, f[i], LINE_TYPE_COLUMNS[i], low=0.0) for i in (1, 2, 3))
        BA = _number(p, k, line, f[4], "BA/-zeta")
        EI = _number(p, k, line, f[5], "EI", low=0.0)
        if EI != 0.0:
            raise InputError("moordyn", _where(p, k, f[5][1], line),
                             "EI = 0 (a string carries no bending: this project's lines have no bending stiffness)")
        Cd, Ca, CdAx, CaAx = (_number(p, k, line, f[i], LINE_TYPE_COLUMNS[i], low=0.0) for i in (6, 7, 8, 9))
        if diam <= 0.0 or mass <= 0.0 or EA <= 0.0:
            raise InputError("moordyn", _where(p, k, f[1][1], line), "a line type with Diam, Mass/m and EA > 0")
        types[f[0][0]] = {"diameter": diam, "mass_per_length": mass, "EA": EA, "BA": BA, "Cdn": Cd, "Can": Ca,
                          "Cdt": CdAx, "Cat": CaAx, "where": _where(p, k, 0, line)}
    points = []
    for k, line, f in rows["points"]:
        _enough(p, k, line, f, POINT_COLUMNS, "a point")
        ident = int(_number(p, k, line, f[0], "the point's ID", low=1))
        attach = re.sub(r"\d+$", "", f[1][0].upper())
        if attach in ("BODY", "B"):
            raise InputError("moordyn", _where(p, k, f[1][1], line),
                             "a point Fixed, Vessel (Coupled) or Free: points on 6-DOF bodies are not modelled")
        if attach not in ATTACHMENTS:
            raise InputError("moordyn", _where(p, k, f[1][1], line),
                             "an attachment Fixed, Vessel (Coupled) or Free (Connect in v1)")
        x, y, z = (_number(p, k, line, f[i], POINT_COLUMNS[i]) for i in (2, 3, 4))
        mass, volume, CdA, Ca = (_number(p, k, line, f[i], POINT_COLUMNS[i], low=0.0) for i in (5, 6, 7, 8))
        points.append({"id": ident, "attachment": ATTACHMENTS[attach], "position": (x, y, z), "mass": mass,
                       "volume": volume, "CdA": CdA, "Ca": Ca, "where": _where(p, k, 0, line)})
    ids = [pt["id"] for pt in points]
    lines = []
    for k, line, f in rows["lines"]:
        _enough(p, k, line, f, LINE_COLUMNS[:-1], "a line")
        ident = int(_number(p, k, line, f[0], "the line's ID", low=1))
        if f[1][0] not in types:
            raise InputError("moordyn", _where(p, k, f[1][1], line),
                             "a line type of the LINE TYPES section (" + ", ".join(types) + ")")
        ends = []
        for i in (2, 3):
            name = f[i][0]
            digits = re.sub(r"^[A-Za-z]+", "", name)
            if not digits.isdigit() or int(digits) not in ids or (name[:1].isalpha() and
                                                                  name[0].upper() not in ("P", "C")):
                raise InputError("moordyn", _where(p, k, f[i][1], line),
                                 f"the ID of a point of the POINTS section ({', '.join(map(str, ids))})")
            ends.append(ids.index(int(digits)))
        length = _number(p, k, line, f[4], "UnstrLen", low=0.0)
        segs = _number(p, k, line, f[5], "NumSegs", low=1)
        if length <= 0.0 or segs != int(segs):
            raise InputError("moordyn", _where(p, k, f[4][1] if length <= 0.0 else f[5][1], line),
                             "UnstrLen > 0 and a whole number of segments NumSegs >= 1")
        lines.append({"id": ident, "type": f[1][0], "ends": tuple(ends), "length": length, "n_segments": int(segs),
                      "where": _where(p, k, 0, line)})
    options, aside = {}, []
    for k, line, f in rows["options"]:
        if len(f) < 2:
            raise InputError("moordyn", _where(p, k, f[0][1], line), "an option row 'value key'")
        key = f[1][0].lower()
        if key in ASIDE:
            aside.append(f[1][0])
            continue
        if key == "seafloorfile":  # MoorDyn-C's 3-D seafloor: beside the input file, else as given
            beside = p.parent / f[0][0]
            found = beside if beside.is_file() else Path(f[0][0])
            if not found.is_file():
                raise InputError("moordyn", _where(p, k, f[0][1], line), f"a seafloor file that exists ({beside} "
                                 "beside the input file, or the path as given)")
            options["seafloor"] = str(found)
            continue
        if key == "wavekin":
            kind = _number(p, k, line, f[0], f[1][0])
            if kind not in WAVEKIN:
                raise InputError("moordyn", _where(p, k, f[0][1], line),
                                 "WaveKin " + " or ".join(f"{c} ({what})" for c, what in WAVEKIN.items()))
            if kind == 7 and not (p.parent / "wave_frequencies.txt").is_file():
                raise InputError("moordyn", _where(p, k, f[0][1], line),
                                 f"WaveKin 7 with its components file {p.parent / 'wave_frequencies.txt'} beside the "
                                 "input file (rows omega re im [beta])")
            options["wavekin"] = int(kind)
            continue
        if key in ZERO_ONLY:
            if _number(p, k, line, f[0], f[1][0]) != 0.0:
                raise InputError("moordyn", _where(p, k, f[0][1], line),
                                 f"{f[1][0]} = 0: {ZERO_ONLY[key]} are not modelled (still water, or a uniform "
                                 "current given as current=...)")
            continue
        if key not in OPTIONS:
            raise InputError("moordyn", _where(p, k, f[1][1], line),
                             "an option MoorDyn v2 documents (" + ", ".join(sorted(set(OPTIONS) | ASIDE | set(ZERO_ONLY) | {"wavekin", "seafloorfile"}))
                             + ")")
        options[OPTIONS[key]] = _number(p, k, line, f[0], f[1][0], low=0.0)
    if "depth" not in options:
        raise InputError("moordyn", f"{p}: no WtrDpth option", "a water depth (an OPTIONS row 'DEPTH WtrDpth')")
    outputs = []
    for k, line, f in rows["outputs"]:
        for name, col in f:
            m = CHANNEL.match(name)
            if m is None:
                raise InputError("moordyn", _where(p, k, col, line),
                                 "an output channel FairTen#, AnchTen#, or Point#PX/PY/PZ/FX/FY/FZ (Con#px in v1)")
            if m.group(1):
                kind, index, quantity = m.group(1).lower(), int(m.group(2)), "TEN"
                if not 1 <= index <= len(lines):
                    raise InputError("moordyn", _where(p, k, col, line), f"a line number 1..{len(lines)}")
            else:
                kind, index, quantity = "point", int(m.group(4)), m.group(5).upper()
                if index not in ids:
                    raise InputError("moordyn", _where(p, k, col, line),
                                     f"the ID of a point of the POINTS section ({', '.join(map(str, ids))})")
            outputs.append(Channel(name, kind, index, quantity))
    failures = tuple(_failure(p, k, line, f, ids, [ln["id"] for ln in lines]) for k, line, f in rows["failures"])
    if not points or not lines:
        raise InputError("moordyn", f"{p}: {len(points)} points, {len(lines)} lines",
                         "a file with a POINTS and a LINES section, each with at least one row")
    return MoorDynInput(str(p), types, tuple(points), tuple(lines), options, tuple(outputs), tuple(aside), failures)


def _failure(path, k, line, f, point_ids, line_ids):
    """A FAILURE row as a failure of this project (indices, not IDs)."""
    _enough(path, k, line, f, FAILURE_COLUMNS, "a failure")
    name = f[1][0]
    digits = re.sub(r"^[Pp]", "", name)
    if not digits.isdigit() or int(digits) not in point_ids:
        raise InputError("moordyn", _where(path, k, f[1][1], line), "the ID of a point of the POINTS section ("
                         + ", ".join(map(str, point_ids)) + "): failures at rod ends are not modelled")
    released = []
    for item in f[2][0].split(","):
        if not item.strip().isdigit() or int(item) not in line_ids:
            raise InputError("moordyn", _where(path, k, f[2][1], line), "line IDs of the LINES section separated by "
                             "commas (" + ", ".join(map(str, line_ids)) + ")")
        released.append(line_ids.index(int(item)))
    time, tension = (_number(path, k, line, f[i], FAILURE_COLUMNS[i], low=0.0) for i in (3, 4))
    if time == 0.0 and tension == 0.0:
        raise InputError("moordyn", _where(path, k, f[3][1], line), "a FailTime > 0 or a FailTen > 0 (what breaks "
                         "the lines; 0 sets neither)")
    return {"point": point_ids.index(int(digits)), "lines": tuple(released), "time": time, "tension": tension}


def _enough(path, k, line, fields, columns, what):
    """Refuse a row of fewer fields than ``columns``, naming them."""
    if len(fields) < len(columns):
        raise InputError("moordyn", _where(path, k, fields[-1][1], line),
                         f"{len(columns)} fields of {what} ({' '.join(columns)}); {len(fields)} given")


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def write_out(path, times, columns: dict, units: dict) -> Path:
    """MoorDyn-C's main output file: ``Time`` and ``columns`` (name -> values at ``times``),
    a units row, MoorDyn-C's number formats (see the module docstring). Written to a
    temporary file and renamed, so that a killed run leaves no half file."""
    path = Path(path)
    out = [f"{'Time':>10}" + "".join(f"{name:>20}" for name in columns),
           f"{'(s)':>10}" + "".join(f"{units[name]:>20}" for name in columns)]
    values = [np.asarray(v, dtype=float) for v in columns.values()]
    for k, t in enumerate(np.asarray(times, dtype=float)):
        out.append(f"{t:>10.4f}" + "".join(f"{v[k]:>20.7e}" for v in values))
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(out) + "\n")
    tmp.replace(path)
    return path


#: The units rows of the tables :func:`input_text` writes.
TABLE_UNITS = {"line types": ("(name)", "(m)", "(kg/m)", "(N)", "(N-s/-)", "(N-m^2)", "(-)", "(-)", "(-)", "(-)"),
               "points": ("(#)", "(-)", "(m)", "(m)", "(m)", "(kg)", "(m^3)", "(m^2)", "(-)"),
               "lines": ("(#)", "(name)", "(#)", "(#)", "(m)", "(-)", "(-)")}


def _header(title, names, units):
    """A section's divider and its two header rows (names, units)."""
    return [f"---------------------- {title} ----------------------", "  ".join(names), "  ".join(units)]


def input_text(title, line_types, points, lines, options, outputs=()) -> str:
    """A MoorDyn v2 input file: ``line_types`` (name -> a mapping of diameter,
    mass_per_length, EA, BA, Cdn, Can, Cdt, Cat), ``points`` (mappings of attachment,
    position in MoorDyn's frame, mass, volume, CdA, Ca), ``lines`` (mappings of type, ends
    (indices into ``points``), length, n_segments), ``options`` (MoorDyn's key -> value) and
    ``outputs`` (channel names). Every number is written in full (``repr``), so that a file
    written and read back holds the same values."""
    kind = {FIXED: "Fixed", VESSEL: "Coupled", FREE: "Free"}
    out = ["--------------------- MoorDyn Input File ------------------------------------", title]
    out += _header("LINE TYPES", LINE_TYPE_COLUMNS, TABLE_UNITS["line types"])
    out += [" ".join([name] + [repr(float(t[k])) for k in ("diameter", "mass_per_length", "EA", "BA")] + ["0"]
                     + [repr(float(t[k])) for k in ("Cdn", "Can", "Cdt", "Cat")]) for name, t in line_types.items()]
    out += _header("POINTS", POINT_COLUMNS, TABLE_UNITS["points"])
    out += [" ".join([str(i + 1), kind[pt["attachment"]]] + [repr(float(c)) for c in pt["position"]]
                     + [repr(float(pt[k])) for k in ("mass", "volume", "CdA", "Ca")]) for i, pt in enumerate(points)]
    out += _header("LINES", LINE_COLUMNS, TABLE_UNITS["lines"])
    out += [f"{k + 1} {ln['type']} {ln['ends'][0] + 1} {ln['ends'][1] + 1} {float(ln['length'])!r} "
            f"{int(ln['n_segments'])} -" for k, ln in enumerate(lines)]
    out.append("---------------------- OPTIONS -----------------------------------------")
    out += [f"{value!r}  {key}" for key, value in options.items()]
    if outputs:
        out.append("---------------------- OUTPUTS -----------------------------------------")
        out += list(outputs)
        out.append("END")
    out.append("------------------------- need this line --------------------------------------")
    return "\n".join(out) + "\n"


