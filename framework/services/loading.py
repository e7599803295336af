"""Reading results back: the JSON record, the time series (``.pvd`` or ``.xdmf``), a saved state.

:func:`load` tells them by their suffix. A series comes back as a :class:`Series`: the frame
times, the node positions of every frame, and every point and cell field by name, each an
array with the frame as its first axis. A state (``--save-state``) comes back as a
:class:`SavedState`, which ``--restart`` continues from.
"""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import attrs
import numpy as np

from ..core.errors import InputError


@attrs.frozen
class Series:
    """A written time series, read back: ``t (n_frames,)``, ``x (n_frames, n_nodes, 3)``,
    ``point_data[name] (n_frames, n_nodes, ...)``, ``cell_data[name] (n_frames, n_cells, ...)``
    (the cells of all blocks in order) and the cells ``[(type, connectivity), ...]``."""

    t: np.ndarray
    x: np.ndarray
    point_data: dict
    cell_data: dict
    cells: list

    def __len__(self):
        return self.t.size


@attrs.frozen
class SavedState:
    """A state saved at the end of a run: ``t``, nodal ``x``, ``v``, ``acc`` (n_nodes, dim),
    the ``problem`` name and its ``params`` (a dict), and the integrator's ``memory`` (arrays
    by name: what it carries from step to step, so that a continued run takes the same steps)."""

    t: float
    x: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    problem: str
    params: dict
    memory: dict = attrs.field(factory=dict)


def load(path):
    """A result file read back: the JSON record (a dict), a ``.pvd`` or ``.xdmf`` series
    (:class:`Series`), or an ``.npz`` state (:class:`SavedState`)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("path", str(path), "an existing result file (.json, .pvd, .xdmf or .npz)")
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError("path", str(path), f"a JSON record ({exc})") from None
    if suffix == ".pvd":
        return _read_pvd(path)
    if suffix == ".xdmf":
        return _read_xdmf(path)
    if suffix == ".npz":
        return load_state(path)
    raise InputError("path", str(path), "a .json record, a .pvd or .xdmf series, or a .npz state")


def _stack(frames, key):
    names = frames[0][key].keys()
    return {name: np.stack([np.asarray(f[key][name]) for f in frames]) for name in names}


def _cells_flat(cell_data: dict) -> dict:
    return {name: np.concatenate([np.asarray(b) for b in blocks]) for name, blocks in cell_data.items()}


def _read_pvd(path: Path) -> Series:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError("path", str(path), f"a ParaView collection ({exc})") from None
    entries = [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]
    if not entries:
        raise InputError("path", str(path), "a collection with at least one frame")
    import meshio  # 0.08 s to import: only where a file is read

    frames = []
    for t, name in entries:
        mesh = meshio.read(path.parent / name)
        frames.append({"x": mesh.points, "point": mesh.point_data, "cell": _cells_flat(mesh.cell_data),
                       "cells": [(c.type, c.data) for c in mesh.cells]})
    return Series(t=np.array([t for t, _ in entries]), x=np.stack([f["x"] for f in frames]),
                  point_data=_stack(frames, "point"), cell_data=_stack(frames, "cell"), cells=frames[0]["cells"])


def _read_xdmf(path: Path) -> Series:
    from meshio.xdmf import TimeSeriesReader

    try:
        with TimeSeriesReader(path) as reader:
            points, cells = reader.read_points_cells()
            frames = []
            for k in range(reader.num_steps):
                t, point_data, cell_data = reader.read_data(k)
                frames.append({"t": float(t), "point": point_data, "cell": _cells_flat(cell_data)})
    except ImportError:
        raise InputError("path", str(path), "h5py installed to read XDMF + HDF5 (pip install "
                         "'cosserat-strings[xdmf]')") from None
    point = _stack(frames, "point")
    x = point["position"] if "position" in point else points[None] + point["displacement"]
    return Series(t=np.array([f["t"] for f in frames]), x=x, point_data=point, cell_data=_stack(frames, "cell"),
                  cells=[(c.type, c.data) for c in cells])


def save_state(path, t, x, v, acc, problem: str, params: dict, memory: dict | None = None):
    """Write a state as ``.npz`` (arrays, the problem and its parameters as JSON, and the
    integrator's memory as ``memory.NAME`` arrays)."""
    from .output import write_atomically

    extra = {f"memory.{k}": np.asarray(v) for k, v in (memory or {}).items()}

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, t=np.float64(t), x=np.asarray(x), v=np.asarray(v), acc=np.asarray(acc),
                     problem=np.str_(problem), params=np.str_(json.dumps(params)), **extra)
    return write_atomically(Path(path), write)


def load_state(path) -> SavedState:
    """A state written by :func:`save_state` (``--save-state``)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            memory = {k.split(".", 1)[1]: data[k].copy() for k in data.files if k.startswith("memory.")}
            state = SavedState(t=float(data["t"]), x=data["x"].copy(), v=data["v"].copy(), acc=data["acc"].copy(),
                               problem=str(data["problem"]), params=json.loads(str(data["params"])), memory=memory)
    except (OSError, KeyError, ValueError, EOFError) as exc:  # EOFError: an empty file
        raise InputError("--restart", str(path), f"a state written by --save-state ({exc})") from None
    if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.v)) and np.all(np.isfinite(state.acc))):
        raise InputError("--restart", str(path), "a state with finite positions, velocities and accelerations")
    return state
