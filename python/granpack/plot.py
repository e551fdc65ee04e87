"""Figures. matplotlib is imported here only, and only when a figure is drawn; figures are built
on matplotlib.figure.Figure (no pyplot, no GUI backend), with one collection for all disks so
that 10^5 disks draw in a second or two."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .packing import STOP_REASONS, Packing, atomic_path

STOP_COLORS = {"floor": "#4c72b0", "wall": "#dd8452", "perched": "#c44e52", "cradled": "#8c8c8c"}


def packing_figure(packing: Packing, *, color_by: str = "stop", title: str | None = None,
                   width_in: float = 6.0):
    """Disks to scale, coloured by stop reason (``color_by="stop"``) or by radius ("size")."""
    from matplotlib.collections import EllipseCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    if color_by not in ("stop", "size"):
        raise ValueError(f"color_by must be 'stop' or 'size', got {color_by!r}")
    p = packing
    if p.n:
        x_lo, x_hi = (0.0, p.width) if p.walls else (float((p.centers[:, 0] - p.radii).min()),
                                                     float((p.centers[:, 0] + p.radii).max()))
    else:
        x_lo, x_hi = 0.0, p.width
    top = max(p.height, 0.1 * (x_hi - x_lo))
    aspect = top * 1.05 / (x_hi - x_lo)
    fig = Figure(figsize=(width_in, max(2.0, min(3 * width_in, width_in * aspect + 0.8))),
                 layout="constrained")
    ax = fig.add_subplot()
    d = 2 * p.radii
    coll = EllipseCollection(d, d, np.zeros(p.n), units="xy", offsets=p.centers,
                             offset_transform=ax.transData, linewidths=0.3 if p.n < 5000 else 0,
                             edgecolors="k", rasterized=p.n > 2000)
    if color_by == "stop":
        coll.set_facecolor([STOP_COLORS[s] for s in p.stop])
        handles = [Line2D([], [], marker="o", ls="", color=STOP_COLORS[s],
                          label=f"{s} ({c})") for s, c in p.stop_counts().items() if c]
        if handles:
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8,
                      frameon=False)
    else:
        coll.set_array(p.radii)
        coll.set_cmap("viridis")
        fig.colorbar(coll, ax=ax, label="radius", shrink=0.6)
    ax.add_collection(coll)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(0, top * 1.05)
    ax.set_aspect("equal")
    ax.axhline(0, color="k", lw=1.5)
    if p.walls:
        for xw in (0.0, p.width):
            ax.axvline(xw, color="k", lw=1.5)
    ax.set_title(title or f"{p.n} disks, theta = {p.theta:g}, C = {p.cohesion:g}", fontsize=10)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return fig


def save(fig, path, dpi: int = 150) -> Path:
    """Write a figure to ``path``, complete or not at all."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    return path


__all__ = ["packing_figure", "save", "STOP_COLORS", "STOP_REASONS"]
