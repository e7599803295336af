"""Figures with matplotlib (Agg): the one plotting module, used by the CLI and reports."""
from __future__ import annotations

from pathlib import Path

import attrs
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


@attrs.frozen
class Curve:
    """One line or marker series of a panel."""

    x: object
    y: object
    label: str | None = None
    style: str = "-"
    kwargs: dict = attrs.field(factory=dict)


@attrs.frozen
class Panel:
    """One set of axes: curves, labels (with units) and scales."""

    curves: list
    xlabel: str
    ylabel: str
    title: str | None = None
    xscale: str = "linear"
    yscale: str = "linear"
    legend: bool = True


def save_panels(path, panels, suptitle=None, width=5.2, height=4.0) -> Path:
    """Draw ``panels`` side by side and write a PNG; returns the path."""
    path = Path(path)
    fig, axes = plt.subplots(1, len(panels), figsize=(width * len(panels), height), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        for c in panel.curves:
            ax.plot(c.x, c.y, c.style, label=c.label, **c.kwargs)
        ax.set_xscale(panel.xscale)
        ax.set_yscale(panel.yscale)
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel(panel.ylabel)
        if panel.title:
            ax.set_title(panel.title)
        ax.grid(True, which="both", alpha=0.3)
        if panel.legend and any(c.label for c in panel.curves):
            ax.legend(fontsize=8)
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout()
    tmp = path.with_name(path.name + ".part.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
