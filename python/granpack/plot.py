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
    from matplotlib.lines import Line2D

    if color_by not in ("stop", "size"):
        raise ValueError(f"color_by must be 'stop' or 'size', got {color_by!r}")
    p = packing
    fig, ax = _frame_axes(p, width_in, title or f"{p.n} disks, theta = {p.theta:g}, C = {p.cohesion:g}")
    coll = _disks(ax, p, face=None, edge="k")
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
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return fig


def _disks(ax, p, face="0.92", edge="0.6"):
    """All disks to scale as one collection (rasterised when large)."""
    from matplotlib.collections import EllipseCollection

    d = 2 * p.radii
    coll = EllipseCollection(d, d, np.zeros(p.n), units="xy", offsets=p.centers,
                             offset_transform=ax.transData, edgecolors=edge,
                             linewidths=0.3 if p.n < 5000 else 0, rasterized=p.n > 2000)
    if face is not None:
        coll.set_facecolor(face)
    ax.add_collection(coll)
    return coll


def _frame_axes(p, width_in=6.0, title=""):
    """A figure sized to the packing's box, with the floor and walls drawn."""
    from matplotlib.figure import Figure

    x_lo, x_hi = (0.0, p.width) if p.walls or p.n == 0 else (
        float((p.centers[:, 0] - p.radii).min()), float((p.centers[:, 0] + p.radii).max()))
    top = max(p.height, 0.1 * (x_hi - x_lo))
    fig = Figure(figsize=(width_in, max(2.0, min(3 * width_in, width_in * top / (x_hi - x_lo) + 0.8))),
                 layout="constrained")
    ax = fig.add_subplot()
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(0, top * 1.05)
    ax.set_aspect("equal")
    ax.axhline(0, color="k", lw=1.5)
    if p.walls:
        for xw in (0.0, p.width):
            ax.axvline(xw, color="k", lw=1.5)
    ax.set_title(title, fontsize=10)
    return fig, ax


def force_network_figure(packing, result, *, quantity: str = "N", threshold: float = 0.02,
                         title: str | None = None):
    """Member forces drawn between disk centres, line width proportional to magnitude.
    ``quantity="N"``: axial forces, compression solid (dark red) and tension dashed (blue), as
    in the paper's Fig. 13; ``"V"``: shear forces (Fig. 14). Members below ``threshold`` of the
    largest force are left out, as the paper did, to keep the figure readable."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    if quantity not in ("N", "V"):
        raise ValueError(f"quantity must be 'N' or 'V', got {quantity!r}")
    p, r = packing, result
    value = r.N if quantity == "N" else r.V
    start = p.centers[r.i]
    normal = np.zeros((r.i.size, 2))
    disk = r.j >= 0
    end = np.where(disk[:, None], p.centers[np.where(disk, r.j, 0)], 0.0)
    sup = ~disk  # support members end at the contact point: centre + r * outward normal
    for jid, n in ((-1, (0.0, -1.0)), (-2, (-1.0, 0.0)), (-3, (1.0, 0.0))):
        normal[r.j == jid] = n
    end[sup] = start[sup] + p.radii[r.i[sup], None] * normal[sup]
    mag = np.abs(value)
    big = mag.max(initial=0.0)
    keep = mag >= threshold * big if big > 0 else np.zeros(mag.size, bool)
    label = "axial force" if quantity == "N" else "shear force"
    fig, ax = _frame_axes(p, title=title or f"{label}s ({keep.sum()} of {mag.size} members drawn)")
    _disks(ax, p)
    widths = 0.3 + 3.5 * mag[keep] / big if big > 0 else []
    segs = np.stack([start[keep], end[keep]], axis=1)
    if quantity == "N":
        tension = value[keep] > 0
        colors = np.where(tension[:, None], np.array([[0.15, 0.35, 0.8, 1]]), np.array([[0.55, 0.05, 0.05, 1]]))
        styles = ["--" if t else "-" for t in tension]
        ax.add_collection(LineCollection(segs, linewidths=widths, colors=colors, linestyles=styles,
                                         capstyle="butt"))
        ax.legend(handles=[Line2D([], [], color=(0.55, 0.05, 0.05), lw=2, label="compression"),
                           Line2D([], [], color=(0.15, 0.35, 0.8), lw=2, ls="--", label="tension")],
                  loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    else:
        ax.add_collection(LineCollection(segs, linewidths=widths, colors="darkgreen", capstyle="butt"))
    loaded = np.flatnonzero(np.abs(r.loads[:, :2]).sum(1) > 0)
    if loaded.size > 60:  # a readable sample of the load arrows on large packings
        loaded = loaded[np.linspace(0, loaded.size - 1, 60).astype(int)]
    if loaded.size and loaded.size < p.n:  # external loads as arrows (not for self-weight)
        f = r.loads[loaded, :2]
        scale = 0.15 * (ax.get_xlim()[1] - ax.get_xlim()[0]) / np.abs(f).max()
        ax.quiver(p.centers[loaded, 0] - f[:, 0] * scale, p.centers[loaded, 1] - f[:, 1] * scale,
                  f[:, 0] * scale, f[:, 1] * scale, angles="xy", scale_units="xy", scale=1,
                  color="k", width=0.003)
    return fig


def rigid_network_figure(packing, result, *, threshold: float = 0.02, title: str | None = None):
    """The rigid force network of a stability check (granpack.stability): every contact force
    is a compression, drawn centre to centre (to the contact point at the floor and walls) with
    line width proportional to N; the key gives the widths' forces. Contacts below
    ``threshold`` of the largest N are left out."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    p, r = packing, result
    start = p.centers[r.i]
    disk = r.j >= 0
    end = np.where(disk[:, None], p.centers[np.where(disk, r.j, 0)], 0.0)
    end[~disk] = start[~disk] + p.radii[r.i[~disk], None] * r.normal[~disk]
    big = r.N.max(initial=0.0)
    keep = r.N >= threshold * big if big > 0 else np.zeros(r.N.size, bool)
    state = "stable" if r.stable else f"unbalanced {r.unbalanced:.3g}"
    fig, ax = _frame_axes(p, title=title or f"rigid contact forces, rotation {r.rotation} ({state}; "
                          f"{keep.sum()} of {r.N.size} contacts drawn)")
    _disks(ax, p)
    width = lambda n: 0.3 + 3.5 * n / big  # noqa: E731
    ax.add_collection(LineCollection(np.stack([start[keep], end[keep]], axis=1),
                                     linewidths=width(r.N[keep]) if big > 0 else [],
                                     colors=[(0.55, 0.05, 0.05, 1)], capstyle="butt"))
    if r.unstable.size:
        ax.plot(*p.centers[r.unstable].T, "x", color="tab:blue", ms=3, label="unstable")
    handles = [Line2D([], [], color=(0.55, 0.05, 0.05), lw=width(f * big), label=f"N = {f * big:.3g}")
               for f in (1.0, 0.5, 0.1)] if big > 0 else []
    ax.legend(handles=handles + ([Line2D([], [], ls="", marker="x", color="tab:blue",
                                         label="unstable disk")] if r.unstable.size else []),
              title="compression", loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8,
              frameon=False)
    return fig


def settle_figure(record, *, title: str | None = None):
    """Settling's error against its run time: unbalanced (SPEC 7.1) after each round."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.5), layout="constrained")
    ax = fig.add_subplot()
    u = np.asarray(record.unbalanced, float)
    floor = u[u > 0].min(initial=1.0) / 10
    ax.semilogy(record.time, np.maximum(u, floor), "o-")
    for k, (t, v) in enumerate(zip(record.time, np.maximum(u, floor))):
        ax.annotate(str(k), (t, v), textcoords="offset points", xytext=(3, 3), fontsize=7)
    if u[-1] == 0:
        ax.annotate("stable", (record.time[-1], floor), textcoords="offset points", xytext=(4, -10))
    ax.set_xlabel("run time (s)")
    ax.set_ylabel("unbalanced / total weight")
    ax.set_title(title or f"settling, rotation {record.rotation}: {record.rounds} rounds, "
                 f"{'converged' if record.converged else record.stop_reason}", fontsize=9)
    return fig


def gradation_figure(gradation, r_max: float, radii=None, *, title: str | None = None):
    """The cumulative curve by number and by mass against diameter (the paper's Fig. 8), with the
    sampled disks' curves over it when ``radii`` is given."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    d = np.linspace(0, 1, 501)
    for basis, style in (("number", "-"), ("mass", "--")):
        ax.plot(2 * r_max * d, 100 * gradation.cdf(d, basis), style, color="k", label=f"curve, by {basis}")
    if radii is not None and len(radii):
        dia = np.sort(2 * np.asarray(radii))
        for w, col, basis in ((np.ones_like(dia), "C0", "number"), (dia**2, "C3", "mass")):
            ax.step(dia, 100 * np.cumsum(w) / w.sum(), where="post", color=col, lw=1.2,
                    label=f"sampled ({len(dia)}), by {basis}")
    ax.set_xlabel("diameter")
    ax.set_ylabel("percent finer")
    ax.set_ylim(0, 102)
    ax.legend(fontsize=8)
    ax.set_title(title or f"gradation {gradation.name or ''}".strip(), fontsize=10)
    return fig


def rose_figure(fab: dict, *, title: str = "contact orientations"):
    """Rose diagram of contact orientations (from granpack.measure.fabric), both directions."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.2, 4.2), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    edges, hist = fab["edges"], fab["histogram"]
    width = np.diff(edges)
    for shift in (0.0, np.pi):
        ax.bar(edges[:-1] + shift, hist, width=width, align="edge", color="C0", edgecolor="k", lw=0.4)
    ax.set_title(f"{title}\nanisotropy {fab['anisotropy']:.3f}", fontsize=10)
    return fig


def random_figure(check: dict, *, title: str = "uniform draws"):
    """Histogram of the uniform draws with the expected count (the paper's Fig. 7)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.2), layout="constrained")
    ax = fig.add_subplot()
    e = check["edges"]
    ax.bar(e[:-1], check["counts"], width=np.diff(e), align="edge", color="0.7", edgecolor="k")
    ax.axhline(check["n"] / len(check["counts"]), color="C3", label="expected")
    ax.set_xlabel("value")
    ax.set_ylabel("count")
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: chi-square {check['chi2']:.1f} on {check['dof']} dof, "
                 f"p = {check['p_value']:.2f}", fontsize=10)
    return fig


def save(fig, path, dpi: int = 150) -> Path:
    """Write a figure to ``path``, complete or not at all."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    return path


__all__ = ["packing_figure", "force_network_figure", "gradation_figure", "rose_figure",
           "random_figure", "save", "STOP_COLORS", "STOP_REASONS"]
