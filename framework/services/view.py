"""A ready ParaView view of a written series: ``cosserat view DIR``.

It writes ``DIR/view.py``, a pvpython script that opens the series (``.pvd``, else
``.xdmf``), warps an XDMF series by its displacement (its mesh is the reference one),
extracts the surface (Tube takes polygonal data, which an unstructured grid is not), draws
the lines as tubes sized to the scene and coloured by ``tension``, and goes to the last
frame. Run it with ``pvpython view.py`` to render ``view.png``, or load it in ParaView's
Python shell; where ``pvpython`` is installed, :func:`render` runs it.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from ..core.errors import InputError
from .output import OutputError, write_atomically

SCRIPT = '''"""ParaView view of {series} (written by cosserat view; run: pvpython view.py)."""
from pathlib import Path

from paraview.simple import (ColorBy, ExtractSurface, GetActiveViewOrCreate, GetAnimationScene, OpenDataFile,
                             Render, ResetCamera, SaveScreenshot, Show, Tube, WarpByVector)

here = Path(__file__).resolve().parent
series = OpenDataFile(str(here / {name!r}))
GetAnimationScene().UpdateAnimationUsingDataTimeSteps()
shape = WarpByVector(Input=series, Vectors=["POINTS", "displacement"]) if {warp!r} else series
surface = ExtractSurface(Input=shape)
bounds = surface.GetDataInformation().GetBounds()
size = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4], 1e-12)
tubes = Tube(Input=surface, Radius=0.005 * size, NumberofSides=12)
view = GetActiveViewOrCreate("RenderView")
display = Show(tubes, view)
ColorBy(display, ("CELLS", "tension"))
display.RescaleTransferFunctionToDataRange(True, False)
display.SetScalarBarVisibility(view, True)
GetAnimationScene().AnimationTime = series.TimestepValues[-1] if series.TimestepValues else 0.0
ResetCamera(view)
Render(view)
SaveScreenshot(str(here / "view.png"), view, ImageResolution=[1200, 800])
'''


def series_in(directory) -> Path:
    """The series a run wrote into ``directory``: its ``.pvd``, else its ``.xdmf``."""
    directory = Path(directory)
    for pattern in ("*.pvd", "*.xdmf"):
        found = sorted(directory.glob(pattern))
        if found:
            return found[0]
    raise InputError("directory", str(directory), "a folder holding a series written by cosserat run --vtu or --xdmf "
                     "(a .pvd or .xdmf file)")


def write_view_script(directory) -> Path:
    """``DIR/view.py`` for the series in ``directory`` (:data:`SCRIPT`)."""
    series = series_in(directory)
    text = SCRIPT.format(series=series.name, name=series.name, warp=series.suffix == ".xdmf")
    return write_atomically(Path(directory) / "view.py", lambda tmp: tmp.write_text(text))


def render(script: Path, timeout: float = 600.0) -> Path | None:
    """Run ``script`` with ``pvpython`` where it is installed; the PNG it rendered, or None."""
    pvpython = shutil.which("pvpython")
    if pvpython is None:
        return None
    done = subprocess.run([pvpython, str(script)], capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        raise OutputError(f"pvpython could not render {script}: {done.stderr.strip().splitlines()[-1:]}")
    return script.parent / "view.png"
