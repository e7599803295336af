"""ParaView output via meshio: one ``.vtu`` per recorded step and a ``.pvd`` collection
(:class:`VTUWriter`), or one XDMF + HDF5 file pair for the whole run (:class:`XDMFWriter`).

The writers are callbacks ``(model, t, state)``; solvers never write files.
Every file is written under a temporary name and renamed into place, and the ``.pvd``
collection is rewritten the same way whenever the series has doubled or a few seconds
have passed, and at the end: a run killed at any moment leaves a valid series (of the
frames up to its last rewrite), and the cost stays linear in the number of frames.
"""
from __future__ import annotations

import math
import os
import time
import xml.sax.saxutils
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core.errors import CosseratError, InputError

if TYPE_CHECKING:  # meshio is imported where a frame is written (0.08 s)
    import meshio

CELL_TYPES = {1: "vertex", 2: "line"}


class OutputError(CosseratError, OSError):
    """Writing a result file failed (disk full, permissions, ...)."""


def write_atomically(path, write) -> Path:
    """Write a file through ``write(tmp_path)`` under a temporary name unique to this process,
    then rename it into place: a reader never sees it half-written. On failure the
    temporary file is removed and :class:`OutputError` names the file that failed."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def _as3d(arr: np.ndarray) -> np.ndarray:
    """Pad the last axis of a (..., 2) array to (..., 3) with z = 0."""
    if arr.shape[-1] == 3:
        return arr
    pad = np.zeros(arr.shape[:-1] + (3 - arr.shape[-1],))
    return np.concatenate([arr, pad], axis=-1)


def ensure_writable(directory) -> Path:
    """Create ``directory`` if needed and check that files can be written there."""
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".cosserat-write-test.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError("--out", str(path), f"a writable directory ({exc.strerror or exc})") from None
    return path


class OutputLock:
    """An output folder held by one run: ``DIR/.cosserat.lock`` holds its process id. A second
    run into a held folder is refused (:class:`InputError`, naming the holder); a lock left by
    a process that no longer exists (a killed run) is taken over. Use as a context manager."""

    def __init__(self, directory):
        self.path = Path(directory) / ".cosserat.lock"

    def __enter__(self):
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._holder()
                if holder is not None and _alive(holder):
                    raise InputError("--out", str(self.path.parent),
                                     f"a folder no other run is writing into (process {holder} holds "
                                     f"{self.path.name}; wait for it, or choose another --out)") from None
                self.path.unlink(missing_ok=True)  # left by a run that is gone
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(str(os.getpid()))
            return self
        raise InputError("--out", str(self.path.parent), "a folder whose lock can be taken")

    def _holder(self):
        try:
            return int(self.path.read_text().strip() or -1)
        except (OSError, ValueError):
            return None

    def __exit__(self, *exc):
        if self._holder() == os.getpid():
            self.path.unlink(missing_ok=True)
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return pid > 0


def mesh_of(model, x, v, acc, t) -> meshio.Mesh:
    """The meshio mesh of one state: current positions as points, line cells.

    A group of one-node elements (point bodies) is point data instead, where there are lines:
    ``point_body`` (its group index + 1 at its nodes, 0 elsewhere) and its ``cell_data`` fields
    (a point mass's ``mass``) at its nodes. Alone in a model, it is vertex cells.

    Point data ``displacement``, ``velocity``, ``acceleration`` and the fields the loads
    offer (``seabed_force``, ``drag_force``); cell data from each group's ``cell_data`` (``stretch``,
    ``tension``, ``director`` for strings), the contact forces on each cell's ends,
    ``contact_force_1`` and ``contact_force_2``, and ``group``, the index of the cell's element
    group (its line type, where each line type is a group of its own).
    """
    contact = model.assembler().contact_forces(x, acc, t, v)
    # Point bodies (one-node groups) are point data where lines are drawn: as cells they would
    # carry zeros in every line field and pull its colour range down.
    bodies = {i for i, g in enumerate(model.groups) if g.n_nodes_e == 1}
    if len(bodies) == len(model.groups):
        bodies = set()
    blocks, per_block, cell_groups = [], [], []
    point_fields = {}
    for index, (group, cf) in enumerate(zip(model.groups, contact)):
        fields = {k: np.asarray(v) for k, v in group.cell_data(x).items()}
        if index in bodies:
            nodes = group.conn[:, 0]
            body = point_fields.setdefault("point_body", np.zeros(len(x), dtype=np.int32))
            body[nodes] = index + 1
            for name, arr in fields.items():
                field = point_fields.setdefault(name, np.zeros((len(x),) + arr.shape[1:]))
                field[nodes] = arr
            continue
        blocks.append((CELL_TYPES.get(group.n_nodes_e, "line"), group.conn))
        fields["group"] = np.full(group.n_elems, index, dtype=np.int32)
        fields["contact_force_1"] = cf[:, 0]
        fields["contact_force_2"] = cf[:, -1]
        per_block.append(fields)
        cell_groups.append(group)
    names = sorted({k for f in per_block for k in f})
    cell_data = {}
    for name in names:
        shapes = [f[name].shape[1:] for f in per_block if name in f]
        arrays = []
        for group, fields in zip(cell_groups, per_block):
            arr = fields.get(name, np.zeros((group.n_elems,) + shapes[0]))
            arrays.append(_as3d(arr) if arr.ndim == 2 and arr.shape[1] == 2 else arr)
        cell_data[name] = arrays
    point_data = {"displacement": _as3d(x - model.X), "velocity": _as3d(v), "acceleration": _as3d(acc)}
    point_data.update({k: _as3d(a) if a.ndim == 2 and a.shape[1] == 2 else a for k, a in point_fields.items()})
    for load in model.loads:  # fields a load offers per node (the seabed's force, ...)
        for name, arr in load.point_data(model, x, t, v).items():
            point_data[name] = _as3d(arr) if arr.ndim == 2 and arr.shape[1] == 2 else arr
    import meshio  # 0.08 s to import: only where a frame is written

    return meshio.Mesh(_as3d(x), blocks, point_data=point_data, cell_data=cell_data)


def write_pvd(path: Path, entries) -> None:
    """Write a ParaView collection of ``(time, filename)`` entries, atomically."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    for t, name in entries:
        lines.append(f'    <DataSet timestep="{t:.17g}" group="" part="0" '
                     f'file={xml.sax.saxutils.quoteattr(name)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    write_atomically(path, lambda tmp: tmp.write_text("\n".join(lines)))


class _SeriesWriter:
    """A time series written frame by frame as a callback ``(model, t, state)``: every
    ``every``-th step (the first and, through :meth:`close`, the last always), and whenever
    ``interval`` of time has passed since the last frame. Subclasses write one frame
    (:meth:`_frame`) and the listing that makes the frames a series (:meth:`_list`)."""

    #: The listing is rewritten when the series has doubled since it was last written, or
    #: this many seconds have passed: linear cost in the number of frames (rewritten after
    #: every frame it would be quadratic), while the listing on disk always describes the
    #: frames written up to its last rewrite (and all of them after :meth:`close`).
    PVD_SECONDS = 5.0

    def __init__(self, directory, name: str, every: int = 1, interval: float | None = None):
        self.directory = ensure_writable(directory)
        self.name, self.every, self.interval = name, int(every), interval
        self.entries: list[tuple[float, str]] = []
        self._last_step = None
        self._listed, self._listed_at = 0, time.monotonic()
        self.bytes_written = 0

    def _due(self, t, step):
        if not self.entries:
            return True
        if step % self.every == 0:
            return True
        return self.interval is not None and t - self.entries[-1][0] >= self.interval * (1 - 1e-9)

    def __call__(self, model, t, state):
        # a run that goes on past an event shows its state at the event twice: one frame
        if state.step != self._last_step and self._due(t, state.step):
            self.write(model, t, state)

    def next_step(self, solver) -> int:
        """The next step whose state this series wants (a solver may run compiled up to it)."""
        step = solver.step_index
        nxt = (step // self.every + 1) * self.every
        dt = getattr(solver, "dt", None)
        if self.interval is not None:
            if not dt or not self.entries:
                return step + 1
            wait = self.entries[-1][0] + self.interval * (1 - 1e-9) - solver.t
            nxt = min(nxt, step + max(1, math.ceil(wait / dt - 1e-9)))
        return nxt

    def close(self, model, t, state):
        """Write the final state if it was not written yet, and the whole listing."""
        if self._last_step != state.step:
            self.write(model, t, state)
        self.flush()

    def flush(self):
        """Rewrite the listing with every frame written so far (on close, and on the way out
        of a failed or interrupted run)."""
        if self.entries and self._listed != len(self.entries):
            self._list()  # names the listing if it is the write that fails
            self._listed, self._listed_at = len(self.entries), time.monotonic()

    def write(self, model, t, state):
        mesh = mesh_of(model, state.x, state.v, state.acc, t)
        self.entries.append((float(t), self._frame(model, mesh, float(t))))
        self._last_step = state.step
        if len(self.entries) >= 2 * self._listed or time.monotonic() - self._listed_at >= self.PVD_SECONDS:
            self.flush()

    def _frame(self, model, mesh, t) -> str:
        raise NotImplementedError

    def _list(self):
        raise NotImplementedError


class VTUWriter(_SeriesWriter):
    """Callback writing ``DIR/NAME_000000.vtu ...`` and the collection ``DIR/NAME.pvd``.

    Parameters
    ----------
    directory : path
    name : str
        File stem, e.g. the problem name.
    every : int
        Write every k-th step (the first and, through :meth:`close`, the last always).
    interval : float, optional
        Also write whenever this much time has passed since the last write.
    """

    def __init__(self, directory, name: str, every: int = 1, interval: float | None = None):
        super().__init__(directory, name, every, interval)
        self.pvd = self.path = self.directory / f"{name}.pvd"

    def _frame(self, model, mesh, t):
        import meshio

        filename = f"{self.name}_{len(self.entries):06d}.vtu"
        target = write_atomically(self.directory / filename, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))
        self.bytes_written += target.stat().st_size
        return filename

    def _list(self):
        write_pvd(self.pvd, self.entries)


def portable_xdmf(root):
    """A copy of meshio's XDMF tree that every ParaView XDMF reader opens: each frame a
    ``Uniform`` grid holding its own Geometry and Topology (the same HDF5 data, in place of an
    ``xi:include`` of a separate mesh grid, which the legacy reader shows as an extra block),
    and a polyline or polyvertex topology that states its ``NodesPerElement`` (without it the
    XDMF3 readers abort)."""
    import copy

    root = copy.deepcopy(root)
    domain = root.find("Domain")
    mesh = next((g for g in domain.findall("Grid") if g.get("Name") == "mesh"), None)
    if mesh is None:
        return root
    for topology in mesh.iter("Topology"):
        if topology.get("TopologyType") in ("Polyline", "Polyvertex") and topology.get("NodesPerElement") is None:
            topology.set("NodesPerElement", topology.find("DataItem").get("Dimensions").split()[-1])
    parts = [part for part in mesh if part.tag in ("Geometry", "Topology")]
    for series in domain.findall("Grid"):
        if series.get("GridType") != "Collection":
            continue
        for k, grid in enumerate(series.findall("Grid")):
            grid.set("Name", f"frame{k}")
            grid.set("GridType", "Uniform")
            for include in [c for c in grid if c.tag.endswith("include")]:
                at = list(grid).index(include)
                grid.remove(include)
                for j, part in enumerate(parts):
                    grid.insert(at + j, copy.deepcopy(part))
    domain.remove(mesh)
    return root


def h5py_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("h5py") is not None


class XDMFWriter(_SeriesWriter):
    """Callback writing one XDMF + HDF5 pair, ``DIR/NAME.xdmf`` and ``DIR/NAME.h5``, through
    meshio's ``TimeSeriesWriter``: one file pair however long the run, opened by ParaView
    directly. The mesh is written once, at the reference positions; every frame carries
    the point data ``displacement`` (apply ParaView's *Warp By Vector* to see the current
    shape), ``position``, ``velocity``, ``acceleration`` and the cell data of
    :func:`mesh_of`.

    An HDF5 file that is being written is not consistent on disk, and one killed mid-write
    cannot be read at all. So while the run goes on, the frames go into hidden segment files
    ``.NAME.partNNNN.h5``: at each rewrite of the listing (the cadence of
    :class:`VTUWriter`'s collection) the open segment is closed, the XDMF listing rewritten
    atomically to name only closed segments, and a new segment opened. A run killed at any
    moment leaves a valid series. At the end (:meth:`release`, also on the way out of a
    failed run) the segments are copied into ``NAME.h5``, the listing is pointed at it, and
    the segments are removed. Needs ``h5py`` (``pip install 'cosserat-strings[xdmf]'``).
    """

    def __init__(self, directory, name: str, every: int = 1, interval: float | None = None):
        if not h5py_available():
            raise InputError("--xdmf", True, "h5py installed for XDMF + HDF5 output (pip install "
                             "'cosserat-strings[xdmf]'), or --vtu")
        super().__init__(directory, name, every, interval)
        self.path = self.directory / f"{name}.xdmf"
        self.h5 = self.directory / f"{name}.h5"
        self._writer = None
        self._segments: list[Path] = []

    def _segment(self):
        """Open the next segment file for the frames to come."""
        import h5py

        path = self.directory / f".{self.name}.part{len(self._segments):04d}.h5"
        try:
            self._writer.h5_file = h5py.File(path, "w")
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc}") from None
        self._writer.h5_filename = str(path)  # the name the listing gives this segment's data
        self._segments.append(path)

    def _open(self, model, mesh):
        from meshio.xdmf import TimeSeriesWriter

        self._writer = TimeSeriesWriter(self.path)
        self._segment()
        X = _as3d(np.asarray(model.X, dtype=float))
        self._writer.write_points_cells(X, [(c.type, c.data) for c in mesh.cells])

    def _frame(self, model, mesh, t):
        if self._writer is not None and model.X.shape != self._shape:
            raise OutputError(f"{self.path}: the model changed at t = {t:.6g} (a line failure gave it "
                              f"{model.X.shape[0]} nodes, {self._shape[0]} before); one XDMF series keeps one mesh: "
                              "write --vtu, whose frames each carry their own")
        try:
            if self._writer is None:
                self._open(model, mesh)
                self._shape = model.X.shape
            point_data = dict(mesh.point_data, position=np.asarray(mesh.points))
            self._writer.write_data(t, point_data=point_data, cell_data=dict(mesh.cell_data))
        except OSError as exc:
            raise OutputError(f"cannot write {self._segments[-1]}: {exc.strerror or exc}") from None
        return self.path.name

    def _list(self):
        self._writer.h5_file.close()  # consistent on disk before the listing names it
        self._write_listing(self._writer)
        self._segment()

    def _write_listing(self, writer):
        import xml.etree.ElementTree as ET

        root = portable_xdmf(writer.xdmf_file)
        write_atomically(self.path, lambda tmp: ET.ElementTree(root).write(tmp))

    def close(self, model, t, state):
        try:
            super().close(model, t, state)
        finally:
            self.release()

    def release(self):
        """The end of a run, failed or not: list every frame, copy the segments into ``NAME.h5``,
        point the listing at it and remove the segments."""
        import h5py

        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        try:
            if self._listed != len(self.entries):
                writer.h5_file.close()
                self._write_listing(writer)
                self._listed = len(self.entries)
        finally:
            if writer.h5_file.id.valid:
                writer.h5_file.close()

        def merge(tmp):
            with h5py.File(tmp, "w") as out:
                for segment in self._segments:
                    with h5py.File(segment, "r") as part:
                        for key in part:
                            part.copy(key, out)
        write_atomically(self.h5, merge)
        names = {seg.name for seg in self._segments}
        for item in writer.xdmf_file.iter("DataItem"):
            if item.get("Format") == "HDF" and item.text:
                file, sep, key = item.text.strip().partition(":")
                if file in names:
                    item.text = f"{self.h5.name}:{key}"
        self._write_listing(writer)  # until this is on disk, the listing names the segments, still there
        for segment in self._segments:
            segment.unlink(missing_ok=True)
        self._segments = []
