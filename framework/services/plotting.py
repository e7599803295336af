"""Figures with matplotlib (Agg): the one plotting module, used by the CLI and reports."""
from __future__ import annotations

from pathlib import Path

import attrs
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .output import write_atomically  # noqa: E402
from .results import Trajectory  # noqa: E402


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


def save_figure(fig, path, dpi=110) -> Path:
    """Write ``fig`` as a PNG under a temporary name and rename it into place; close it."""
    try:
        return write_atomically(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))
    finally:
        plt.close(fig)


def save_panels(path, panels, suptitle=None, width=5.2, height=4.0) -> Path:
    """Draw ``panels`` side by side and write a PNG; returns the path."""
    path = Path(path)
    fig, axes = plt.subplots(1, len(panels), figsize=(width * len(panels), height), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        for c in panel.curves:
            ax.plot(c.x, c.y, c.style, label=c.label, **c.kwargs)
        if panel.yscale == "linear" and panel.curves:
            _flat_limits(ax, np.concatenate([np.ravel(np.asarray(c.y, dtype=float)) for c in panel.curves]))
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
    return save_figure(fig, path)


def _string_groups(model):
    return [g for g in model.groups if g.n_nodes_e == 2]


def _projection(frames):
    """The two coordinates with the largest range over all frames (a planar view of 3-D)."""
    pts = np.concatenate([f.reshape(-1, f.shape[-1]) for f in frames])
    if pts.shape[1] == 2:
        return (0, 1)
    order = np.argsort(np.ptp(pts, axis=0))[::-1]
    return tuple(sorted(order[:2]))


def plot_shapes(path, model, frames, times, title, time_label="t", exact=None) -> Path:
    """String shapes at a few times, each element coloured by its tension; ``exact`` (a dict
    with the profile ``x`` and ``z``, as the catenary's) is drawn over the last
    (:func:`shape_figure`)."""
    return save_figure(shape_figure(model, frames, times, title, time_label, exact), Path(path))


def shape_figure(model, frames, times, title, time_label="t", exact=None):
    """The figure of :func:`plot_shapes`: point bodies marked, and compression (a negative
    tension, which a string cannot carry) named in the title."""
    from matplotlib.collections import LineCollection

    i, j = _projection(frames)
    axis_names = "xyz"
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    tensions = [np.concatenate([g.cell_data(x)["tension"] for g in _string_groups(model)]) for x in frames]
    lo, hi = min(t.min() for t in tensions), max(t.max() for t in tensions)
    norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    for k, (x, tension, t) in enumerate(zip(frames, tensions, times)):
        segs = np.concatenate([x[g.conn][:, :, [i, j]] for g in _string_groups(model)])
        lc = LineCollection(segs, cmap="viridis", norm=norm, linewidths=2.0)
        lc.set_array(tension)
        ax.add_collection(lc)
        ax.plot(x[:, i], x[:, j], ".", ms=3, color="0.4")
        if len(frames) > 1:
            tip = x[-1]
            ax.annotate(f"{time_label}={t:.3g}", (tip[i], tip[j]), fontsize=7, color="0.3")
    for g in model.groups:  # point bodies (clumps, buoys, a tethered mass) as markers at their last place
        if g.n_nodes_e == 1:
            nodes = g.conn[:, 0]
            ax.plot(frames[-1][nodes, i], frames[-1][nodes, j], "o", ms=8, mfc="none", mec="crimson", mew=1.5,
                    label=f"point bodies ({nodes.size})")
            ax.legend(fontsize=8, loc="upper right")
    if lo < 0:  # a string carries no compression: say so where the colours show it
        title = f"{title}\ncompression: T down to {lo:.3g} (a string cannot carry it)"
    levels = []
    for load in model.loads:
        level = load.ground_level
        if level is None:
            continue
        if level not in levels:  # a seabed: its line, once
            levels.append(level)
            ax.axhline(level, color="saddlebrown", lw=1.2, label=load.ground_label)
        last = frames[-1]
        span = max(float(np.ptp(last[:, i])), 1e-300)
        for g in _string_groups(model):  # where each line last leaves it, along the line's own elements
            if not load.acts_on(g):
                continue
            along = np.concatenate([g.conn[:, 0], g.conn[-1:, 1]])
            on = np.flatnonzero(last[along, j] <= level + 1e-4 * span)  # on it, to the eye
            if on.size and on.max() < along.size - 1:
                td = last[along[on.max()]]
                ax.plot([td[i]], [td[j]], "v", color="saddlebrown", ms=7,
                        label=f"touchdown ({axis_names[i]} = {td[i]:.4g})")
        ax.legend(fontsize=8, loc="upper left")
    if exact and "x" in exact and "z" in exact and x.shape[1] >= 2:
        ax.plot(exact["x"], exact["z"], "k--", lw=1.0, label="exact")
        ax.legend(fontsize=8, loc="lower right")
    ax.autoscale()
    ax.margins(0.1)  # room for the time labels at the tips
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"{axis_names[i]} [length]")
    ax.set_ylabel(f"{axis_names[j]} [length]")
    ax.set_title(title)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, label="tension T = P g*(a) [force]")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def element_midpoints(model, group):
    """Material coordinate of each element's centre: the arc length of the natural length.
    With the model's ``xi`` where it was given; otherwise, for a chain of elements with
    natural lengths ``D``, their running sum (0 to L), not the arc length of the reference
    positions (which differ where the reference state is stretched)."""
    D = group.D
    if D is None:
        return model.xi[group.conn].mean(axis=1)
    D = np.asarray(D, dtype=float) * np.ones(group.n_elems)
    chain = group.n_elems > 0 and np.array_equal(group.conn[1:, 0], group.conn[:-1, 1])
    if not model.xi_given and chain:
        return np.cumsum(D) - 0.5 * D
    return model.xi[group.conn[:, 0]] + 0.5 * D


def _flat_limits(ax, values):
    """Axis limits for data constant to round-off: ``1e-12`` relative scatter drawn to fill the
    axes would look like a zig-zag; the axes then span 0.1 % of the value, and say so."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return
    mid, size = float(np.median(v)), float(np.abs(v).max())
    if np.ptp(v) <= 1e-9 * max(size, 1e-300):
        half = 1e-3 * abs(mid) if mid else 1.0
        ax.set_ylim(mid - half, mid + half)
        ax.text(0.02, 0.95, f"constant to {np.ptp(v) / max(size, 1e-300):.0e} (relative)", transform=ax.transAxes,
                fontsize=7, va="top", color="0.3")


def plot_result(result, directory, name, exact=None, summary=None) -> list:
    """The standard figures of a run: shapes, stretch and tension along the string, and
    for dynamic runs energy and angular momentum against time, and the problem's own
    histories (entries of ``summary`` with a value per recorded time: a mooring line's
    fairlead and anchor tensions, a cable's sag). Returns the paths."""
    directory = Path(directory)
    model = result.model
    dynamic = isinstance(result, Trajectory)
    paths = []
    if dynamic:
        picks = np.unique(np.linspace(0, len(result.t) - 1, 5).round().astype(int))
        frames, times = [result.x[k] for k in picks], [result.t[k] for k in picks]
        final = result.x[-1]
    else:
        frames, times, final = [result.x], [1.0], result.x
    paths.append(plot_shapes(directory / f"{name}_shape.png", model, frames, times,
                             f"{name}: shape" + ("" if dynamic else " (static equilibrium, full load)"),
                             "t" if dynamic else "load factor", exact=None if dynamic else exact))
    groups = _string_groups(model)
    if groups:
        g = groups[0]
        data = g.cell_data(final)
        xi = element_midpoints(model, g)
        sc = [Curve(xi, data["stretch"], "Cosserat points", "o-")]
        tc = [Curve(xi, data["tension"], "Cosserat points", "o-")]
        profile = exact and isinstance(exact.get("xi"), list) and not dynamic
        if profile and isinstance(exact.get("stretch"), list):
            sc.append(Curve(exact["xi"], exact["stretch"], "exact", "k--"))
        if profile and isinstance(exact.get("tension"), list):
            tc.append(Curve(exact["xi"], exact["tension"], "exact", "k--"))
        when = f" at t={result.t[-1]:.4g}" if dynamic else ""
        paths.append(save_panels(directory / f"{name}_along.png", [
            Panel(sc, "material coordinate xi: natural arc length [length]", "stretch a [dimensionless]",
                  f"stretch{when}"),
            Panel(tc, "material coordinate xi: natural arc length [length]", "tension T = P g*(a) [force]",
                  f"tension{when}")]))
    if dynamic:
        paths.append(save_panels(directory / f"{name}_energy.png", dynamic_panels(result)))
        panels = []
        for k, series in _histories(summary or {}, len(result.t)).items():
            label = k.replace("_", " ")
            curves = [Curve(result.t, np.asarray(v, dtype=float), label if len(series) == 1 else f"{label} [{i}]", "-")
                      for i, v in enumerate(series)]
            panels.append(Panel(curves, "time t", label, f"{label} against time"))
        if panels:
            paths.append(save_panels(directory / f"{name}_histories.png", panels))
    return paths


def _histories(summary, n_records) -> dict:
    """The entries of ``summary`` with a number per recorded time, each as a list of series:
    one series, or several (a list of them, one per line end, say)."""
    out = {}
    if n_records < 2:
        return out
    for k, v in summary.items():
        if k == "t" or not isinstance(v, list) or not v:
            continue
        if len(v) == n_records and all(isinstance(e, (int, float)) for e in v):
            out[k] = [v]
        elif all(isinstance(row, list) and len(row) == n_records and all(isinstance(e, (int, float)) for e in row)
                 for row in v):
            out[k] = v
    return out


def dynamic_panels(result) -> list:
    """The energies, and the angular momentum where it is conserved: a model with no supports
    and no loads (else they exert a moment, and its change is no failure)."""
    panels = [energy_panel(result)]
    if not result.model.constraints and not result.model.loads:
        panels.append(angular_momentum_panel(result))
    return panels


def energy_panel(result) -> Panel:
    """Kinetic, strain and (where there are dead loads) potential energy, and their total: the
    quantity a conservative run keeps."""
    t = result.t
    K, S = np.asarray(result.kinetic_energy), np.asarray(result.strain_energy)
    curves = [Curve(t, K, "kinetic", "-"), Curve(t, S, "strain", "-")]
    P = np.zeros_like(K) if result.potential_energy is None else np.asarray(result.potential_energy)
    if np.any(P):  # from its start: a large constant (a line's weight far below) would flatten the rest
        curves.append(Curve(t, P - P[0], "potential of the loads, from its start", "-"))
    E = K + S + (P - P[0])
    curves.append(Curve(t, E, "total" + (" (potential from its start)" if np.any(P) else ""), "k-"))
    scale, of = (float(K.max()), "of the largest kinetic energy") if K.max() > 0 else (float(np.abs(E).max()),
                                                                                          "relative")
    drift = np.ptp(E) / scale if scale > 0 else 0.0
    return Panel(curves, "time t", "energy [force x length]", f"energies (total drift {drift:.2e} {of})")


def angular_momentum_panel(result) -> Panel:
    """The component of the angular momentum (about the origin) that is largest over the run:
    about the spin axis of a spinning scene, normal to the plane of a planar one. Its change
    over the run is given relative to its largest value; a run with none says so instead."""
    L = np.asarray(result.angular_momentum)
    k = int(np.argmax(np.abs(L).max(axis=0)))
    Lk, name = L[:, k], "L_" + "xyz"[k]
    size = float(np.abs(Lk).max())
    title = (f"angular momentum (max - min: {np.ptp(Lk) / size:.2e} of its largest)" if size > 0
             else "angular momentum: zero throughout")
    return Panel([Curve(result.t, Lk, f"{name} about the origin", "-")], "time t",
                 f"angular momentum {name} [mass x length^2 / time]", title)
