"""Figures. matplotlib is imported here only, and only when a figure is drawn; figures are built
on matplotlib.figure.Figure (no pyplot, no GUI backend), with one collection for all disks so
that 10^5 disks draw in a second or two. Colours are the Okabe-Ito palette (distinguishable with
the common colour-vision deficiencies); lengths are in the scene's length unit, forces in the
units of the loads (a disk weighs Gs pi r^2)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ._extras import need
from .packing import STOP_REASONS, Packing, atomic_path

# Okabe & Ito (2008): sky blue, bluish green, vermillion, grey
STOP_COLORS = {"floor": "#56B4E9", "wall": "#009E73", "perched": "#D55E00", "cradled": "#BBBBBB",
               "external": "#E69F00"}
COMPRESSION, TENSION = "#D55E00", "#0072B2"        # vermillion solid, blue dashed
SHEAR_POS, SHEAR_NEG = "#009E73", "#CC79A7"        # bluish green solid, reddish purple dashed
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")  # Okabe-Ito
LENGTH = "length units"
ALL_MEMBERS_UP_TO = 3000  # draw every member up to this many; above, thin (and say so)


def _need_matplotlib():
    need("matplotlib")


def packing_figure(packing: Packing, *, color_by: str = "stop", title: str | None = None,
                   width_in: float = 6.0, window=None):
    """Disks to scale, coloured by stop reason or by radius, with the floor and walls drawn.

    Parameters
    ----------
    packing : Packing
    color_by : {"stop", "size"}, default "stop"
    title : str, optional
        Default: one that says what is drawn.
    width_in : float, default 6.0
        Figure width (inches).
    window : (x0, x1, y0, y1), optional
        A measuring window to draw.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    ValueError
        A bad ``color_by``.

    Examples
    --------
    >>> import granpack
    >>> from granpack import plot
    >>> fig = plot.packing_figure(granpack.pack(100, "S", theta=0.4, seed=0), color_by="size")
    >>> len(fig.axes) >= 1
    True
    """
    _need_matplotlib()
    from matplotlib.lines import Line2D

    if color_by not in ("stop", "size"):
        raise ValueError(f"color_by must be 'stop' or 'size', got {color_by!r}")
    p = packing
    fig, ax = _frame_axes(p, width_in, title or f"{p.n} disks, theta = {p.theta:g} rad, C = {p.cohesion:g}")
    coll = _disks(ax, p, face=None, edge="k")
    idx = coll.disk_index  # the disk each circle draws (periodic: images at the seams too)
    handles = []
    if color_by == "stop":
        coll.set_facecolor([STOP_COLORS[s] for s in p.stop[idx]])
        handles = [Line2D([], [], marker="o", ls="", color=STOP_COLORS[s], markeredgecolor="k",
                          markeredgewidth=0.4, label=f"{s} ({c})") for s, c in p.stop_counts().items() if c]
    else:
        coll.set_array(p.radii[idx])
        coll.set_cmap("viridis")
        fig.colorbar(coll, ax=ax, label=f"radius ({LENGTH})", shrink=0.6)
    if window is not None:
        x0, x1, y0, y1 = (float(v) for v in window)
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="k", lw=1.2, ls="--", zorder=5))
        handles.append(Line2D([], [], color="k", ls="--", lw=1.2, label="measuring window"))
    if handles and color_by == "stop":
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8,
                  frameon=False, title="stopped on", title_fontsize=8)
    elif handles:  # the colour bar takes the right-hand side
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8,
                  frameon=False)
    return fig


def _disks(ax, p, face="0.92", edge="0.6"):
    """All disks to scale as one collection (rasterised when large); in a periodic box a disk
    across a seam is drawn at its image on the other side too (``coll.disk_index``: the disk
    of each circle)."""
    from matplotlib.collections import EllipseCollection

    idx = np.arange(p.n)
    c = p.centers
    if getattr(p, "periodic", False):
        x, r, w = c[:, 0], p.radii, p.width
        left, right = np.flatnonzero(x - r < 0), np.flatnonzero(x + r > w)
        idx = np.concatenate([idx, left, right])
        c = np.concatenate([c, c[left] + [w, 0.0], c[right] - [w, 0.0]])
    d = 2 * p.radii[idx]
    coll = EllipseCollection(d, d, np.zeros(idx.size), units="xy", offsets=c,
                             offset_transform=ax.transData, edgecolors=edge,
                             linewidths=0.3 if p.n < 5000 else 0, rasterized=p.n > 2000)
    if face is not None:
        coll.set_facecolor(face)
    coll.disk_index = idx
    ax.add_collection(coll)
    return coll


def _seam_copies(p, segs, *per_segment):
    """Periodic: a segment that leaves the box across a seam is drawn again one period over,
    entering from the other side (the axes clip both at the box)."""
    if not getattr(p, "periodic", False) or not len(segs):
        return (segs,) + per_segment
    xs = segs[:, :, 0]
    out = (xs.max(axis=1) > p.width) | (xs.min(axis=1) < 0)
    shift = np.where(xs.max(axis=1)[out] > p.width, -p.width, p.width)
    copies = segs[out] + np.stack([shift, np.zeros_like(shift)], axis=1)[:, None, :]
    more = tuple(np.concatenate([np.asarray(a), np.asarray(a)[out]]) for a in per_segment)
    return (np.concatenate([segs, copies]),) + more


def _frame_axes(p, width_in=6.0, title=""):
    """A figure sized to the packing's box, floor and walls drawn as hatched solid boundaries,
    axes labelled in length units."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    periodic = getattr(p, "periodic", False)
    x_lo, x_hi = (0.0, p.width) if p.walls or periodic or p.n == 0 else (
        float((p.centers[:, 0] - p.radii).min()), float((p.centers[:, 0] + p.radii).max()))
    span = x_hi - x_lo
    top = max(p.height, 0.1 * span)
    pad = 0.03 * span
    aspect = (top * 1.04 + pad) / (span + 2 * pad)
    fig = Figure(figsize=(width_in, max(2.2, min(3 * width_in, 0.8 * width_in * aspect + 0.9))),
                 layout="constrained")
    ax = fig.add_subplot()
    ax.set_xlim(*((x_lo, x_hi) if periodic else (x_lo - pad, x_hi + pad)))
    ax.set_ylim(-pad, top * 1.04)
    ax.set_aspect("equal")
    style = dict(fc="0.75", ec="k", lw=0.8, hatch="////", zorder=0)
    ax.add_patch(Rectangle((x_lo - pad, -pad), span + 2 * pad, pad, **style))  # the floor
    if p.walls:
        for xw in (x_lo - pad, x_hi):
            ax.add_patch(Rectangle((xw, 0.0), pad, top * 1.04, **style))
    if periodic:  # the seam, at both ends of the period: x = 0 is x = width
        for xs in (x_lo, x_hi):
            ax.axvline(xs, color="tab:purple", ls=":", lw=1.5, zorder=6)
        ax.text(x_hi, top * 1.02, "periodic seam ", color="tab:purple", ha="right", va="top",
                fontsize=7, zorder=6)
    ax.set_xlabel(f"x ({LENGTH})")
    ax.set_ylabel(f"y ({LENGTH})")
    ax.set_title(title, fontsize=10)
    return fig, ax


def _member_ends(p, r):
    """Segments of every member: disk centre to disk centre (periodic: to the image of j
    nearest i), or to the support's contact point."""
    start = p.centers[r.i]
    disk = r.j >= 0
    end = np.where(disk[:, None], p.centers[np.where(disk, r.j, 0)], 0.0)
    if getattr(p, "periodic", False):
        end[:, 0] -= np.where(disk, p.width * np.round((end[:, 0] - start[:, 0]) / p.width), 0.0)
    normal = np.zeros((r.i.size, 2))
    for jid, n in ((-1, (0.0, -1.0)), (-2, (-1.0, 0.0)), (-3, (1.0, 0.0))):
        normal[r.j == jid] = n
    sup = ~disk
    end[sup] = start[sup] + p.radii[r.i[sup], None] * normal[sup]
    return start, end


def force_network_figure(packing, result, *, quantity: str = "N", threshold: float | None = None,
                         title: str | None = None):
    """Member forces drawn between disk centres, line width proportional to magnitude, with a
    key of widths against force.

    Every member is drawn up to ``ALL_MEMBERS_UP_TO`` members (``threshold=None``); above,
    members under 2 % of the largest force are left out, and the title says how many are
    drawn.

    Parameters
    ----------
    packing : Packing
    result : FrameResult
        Of ``granpack.frame.analyze``.
    quantity : {"N", "V"}, default "N"
        "N": axial forces, compression solid and tension dashed (the paper's Fig. 13); "V":
        shear forces (Fig. 14), by sign: V > 0 solid, V < 0 dashed, where V is the shear at end
        j along the member's local y axis (local x from disk i to disk j, i the lower index;
        local y 90 degrees counter-clockwise from it).
    threshold : float, optional
        A fraction of the largest force below which members are left out (sets the rule
        explicitly).
    title : str, optional
        Default: one that says what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    ValueError
        A quantity other than "N" or "V".

    Examples
    --------
    >>> import granpack
    >>> from granpack import plot
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> res = granpack.frame.analyze(m, G=1e6, nu=0.3, P=0.01)
    >>> fig = plot.force_network_figure(m, res, quantity="V")
    """
    _need_matplotlib()
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    if quantity not in ("N", "V"):
        raise ValueError(f"quantity must be 'N' or 'V', got {quantity!r}")
    p, r = packing, result
    value = r.N if quantity == "N" else r.V
    start, end = _member_ends(p, r)
    mag = np.abs(value)
    big = mag.max(initial=0.0)
    if threshold is None:
        threshold = 0.0 if mag.size <= ALL_MEMBERS_UP_TO else 0.02
    keep = (mag >= threshold * big) if big > 0 else np.zeros(mag.size, bool)
    label = "axial forces N" if quantity == "N" else "shear forces V"
    drawn = (f"all {mag.size} members drawn" if keep.sum() == mag.size else
             f"{keep.sum()} of {mag.size} members drawn: those under\n{100 * threshold:g} % of "
             f"the largest |{quantity}| are left out")
    fig, ax = _frame_axes(p, width_in=7.0, title=f"{title or label}\n({drawn})")
    _disks(ax, p)
    width = lambda m: 0.3 + 3.5 * m / big  # noqa: E731  (points; 0.3 for a zero force)
    segs, lw, positive = _seam_copies(p, np.stack([start[keep], end[keep]], axis=1),
                                      mag[keep], value[keep] > 0)
    col_pos, col_neg = (TENSION, COMPRESSION) if quantity == "N" else (SHEAR_POS, SHEAR_NEG)
    colors = np.where(positive[:, None], np.array([_rgba(col_pos)]), np.array([_rgba(col_neg)]))
    dashed_if_positive = quantity == "N"  # tension dashed; for shear the negative sign dashed
    styles = ["--" if (t == dashed_if_positive) else "-" for t in positive]
    if big > 0:
        ax.add_collection(LineCollection(segs, linewidths=width(lw), colors=colors,
                                         linestyles=styles, capstyle="butt", zorder=3))
    if quantity == "N":
        sign = [Line2D([], [], color=COMPRESSION, lw=2, label="compression (N < 0)"),
                Line2D([], [], color=TENSION, lw=2, ls="--", label="tension (N > 0)")]
    else:
        sign = [Line2D([], [], color=SHEAR_POS, lw=2, label="V > 0"),
                Line2D([], [], color=SHEAR_NEG, lw=2, ls="--", label="V < 0")]
    key = [Line2D([], [], color="0.2", lw=width(f * big), label=f"|{quantity}| = {f * big:.3g}")
           for f in (0.25, 0.5, 1.0)] if big > 0 else []
    handles = sign + key + _load_arrows(ax, p, r)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8,
              frameon=False, title=("sign convention:\nlocal x from disk i to j (i < j),\n"
                                    "V along local y (x turned 90° ccw)" if quantity == "V" else None),
              title_fontsize=7, alignment="left")
    return fig


def rigid_network_figure(packing, result, *, threshold: float = 0.02, title: str | None = None):
    """The rigid force network of a stability check (``granpack.stability``).

    Every contact force is a compression, drawn centre to centre (to the contact point at the
    floor and walls) with line width proportional to N; the key gives the widths' forces.

    Parameters
    ----------
    packing : Packing
    result : StabilityResult
        Of ``granpack.stability.check`` on this packing.
    threshold : float, default 0.02
        Contacts below this fraction of the largest N are left out.
    title : str, optional
        Default: one that says what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    p, r = packing, result
    start = p.centers[r.i]
    disk = r.j >= 0
    # along the contact normal (periodic: towards the nearest image): centre to centre, or to
    # the contact point at the floor and walls
    reach = p.radii[r.i] + np.where(disk, p.radii[np.where(disk, r.j, 0)], 0.0)
    end = start + reach[:, None] * r.normal
    big = r.N.max(initial=0.0)
    keep = r.N >= threshold * big if big > 0 else np.zeros(r.N.size, bool)
    state = "stable" if r.stable else f"unbalanced {r.unbalanced:.3g}"
    fig, ax = _frame_axes(p, title=title or f"rigid contact forces, rotation {r.rotation} ({state}; "
                          f"{keep.sum()} of {r.N.size} contacts drawn)")
    _disks(ax, p)
    width = lambda n: 0.3 + 3.5 * n / big  # noqa: E731
    segs, forces = _seam_copies(p, np.stack([start[keep], end[keep]], axis=1), r.N[keep])
    ax.add_collection(LineCollection(segs, linewidths=width(forces) if big > 0 else [],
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
    """Settling's error against its run time: unbalanced (SPEC 7.1) after each round.

    Parameters
    ----------
    record : SettleRecord
        The second value ``granpack.settle`` returns.
    title : str, optional
        Default: one that says what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    """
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
def _rgba(color):
    from matplotlib.colors import to_rgba

    return to_rgba(color)


def _load_arrows(ax, p, r):
    """Applied loads as arrows (when not every disk is loaded: self-weight is not drawn), with
    a legend entry giving their totals; a readable sample of at most 60 arrows."""
    from matplotlib.lines import Line2D

    f_all = r.loads[:, :2]
    loaded = np.flatnonzero(np.abs(f_all).sum(1) > 0)
    if not loaded.size or loaded.size >= p.n:
        return []
    total = f_all[loaded].sum(0)
    shown = loaded[np.linspace(0, loaded.size - 1, 60).astype(int)] if loaded.size > 60 else loaded
    f = f_all[shown]
    span = ax.get_xlim()[1] - ax.get_xlim()[0]
    scale = 0.12 * span / np.abs(f).max()
    ax.quiver(p.centers[shown, 0] - f[:, 0] * scale, p.centers[shown, 1] - f[:, 1] * scale,
              f[:, 0] * scale, f[:, 1] * scale, angles="xy", scale_units="xy", scale=1,
              color="k", width=0.004, zorder=4)
    sample = "" if shown.size == loaded.size else f", {shown.size} of them drawn"
    return [Line2D([], [], color="k", marker=r"$\rightarrow$", ms=12, ls="",
                   label=f"applied loads on {loaded.size} disks{sample}:\n"
                         f"total Fx = {total[0]:.3g}, Fy = {total[1]:.3g};\n"
                         f"largest arrow {np.abs(f).max():.3g}")]


def gradation_figure(gradation, r_max: float, radii=None, *, title: str | None = None):
    """The cumulative curve by number and by mass against diameter on a logarithmic axis.

    Drawn as grading curves are in soil mechanics (the paper's Fig. 8), with the sampled disks'
    curves over it when ``radii`` is given.

    Parameters
    ----------
    gradation : Gradation
    r_max : float
        The largest radius (diameters are 2 r_max d).
    radii : array_like, optional
        Sampled disks.
    title : str, optional
        Default: one that says what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).

    Examples
    --------
    >>> import granpack
    >>> from granpack import plot
    >>> fig = plot.gradation_figure(granpack.gradation.G, 0.08)
    """
    _need_matplotlib()
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    lo = float(gradation.quantile(0.0)) if gradation.quantile(0.0) > 0 else 1e-2
    d = np.unique(np.concatenate([np.geomspace(max(lo, 1e-3) / 1.5, 1.0, 400), gradation.sizes[gradation.sizes > 0]]))
    for basis, style in (("number", "-"), ("mass", "--")):
        ax.plot(2 * r_max * d, 100 * gradation.cdf(d, basis), style, color="k", label=f"curve, by {basis}")
    if radii is not None and len(radii):
        dia = np.sort(2 * np.asarray(radii))
        for w, col, basis in ((np.ones_like(dia), "#0072B2", "number"), (dia**2, "#D55E00", "mass")):
            ax.step(dia, 100 * np.cumsum(w) / w.sum(), where="post", color=col, lw=1.2,
                    label=f"sampled ({len(dia)}), by {basis}")
    ax.set_xscale("log")
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(f"diameter ({LENGTH}, log scale)")
    ax.set_ylabel("percent finer (%)")
    ax.set_ylim(0, 102)
    ax.grid(True, which="both", lw=0.3, color="0.85")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title or f"gradation {gradation.name or ''}".strip(), fontsize=10)
    return fig


def rose_figure(fab: dict, *, title: str = "contact orientations"):
    """Rose diagram of disk-disk contact orientations, drawn in both directions.

    The radius is the number of contacts per bin. The caption defines the anisotropy
    a = 2 (F1 - F2) of the fabric tensor F = <n n> (eigenvalues F1 >= F2).

    Parameters
    ----------
    fab : dict
        Of ``granpack.measure.fabric``.
    title : str, default "contact orientations"

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    """
    _need_matplotlib()
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.6, 5.0), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    edges, hist = fab["edges"], np.asarray(fab["histogram"])
    width = np.diff(edges)
    for shift in (0.0, np.pi):
        ax.bar(edges[:-1] + shift, hist, width=width, align="edge", color="#56B4E9", edgecolor="k", lw=0.4)
    top = max(int(hist.max(initial=0)), 1)
    ticks = np.unique(np.linspace(0, top, 4).round().astype(int))[1:]
    ax.set_rticks(ticks)
    ax.set_rlim(0, top * 1.08)
    # radial labels along the emptiest bin, where no bar hides them
    k = int(np.argmin(hist)) if hist.size else 0
    ax.set_rlabel_position(float(np.degrees(0.5 * (edges[k] + edges[k + 1]))) if hist.size else 0.0)
    ax.tick_params(axis="y", labelsize=7)
    ax.tick_params(axis="x", labelsize=8)
    a = fab["anisotropy"]
    ax.set_title(f"{title} ({int(hist.sum())} disk-disk contacts)", fontsize=10, pad=12)
    direction = fab.get("direction", float("nan"))
    fig.text(0.5, 0.01, f"radius: contacts per {np.degrees(width[0]):.0f}° bin. anisotropy "
             f"a = {a:.3f}, major direction {np.degrees(direction):.0f}°:\na = 2 (F1 - F2), F1 ≥ F2 "
             "the eigenvalues of F = <n n> (0 isotropic, 2 all one direction)",
             ha="center", va="bottom", fontsize=7)
    fig.get_layout_engine().set(rect=(0, 0.08, 1, 0.92))
    return fig


def heap_figure(packing, repose: dict, *, title: str | None = None):
    """A heap with the straight lines fitted to its flanks, and their angles.

    Parameters
    ----------
    packing : Packing
    repose : dict
        Of ``granpack.measure.angle_of_repose(packing)``.
    title : str, optional
        Default: one that says what is drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    """
    _need_matplotlib()
    from matplotlib.lines import Line2D

    p = packing
    fig, ax = _frame_axes(p, title=title or f"heap of {p.n} disks, theta = {p.theta:g} rad")
    coll = _disks(ax, p, face=None, edge="k")
    coll.set_facecolor([STOP_COLORS[s] for s in p.stop])
    handles = []
    top = repose.get("height", p.height)
    for side, color in (("left", "k"), ("right", "k")):
        line = repose.get(f"{side}_line")
        if line is None or not np.isfinite(repose.get(side, np.nan)):
            continue
        a, b = line
        hs = np.array([0.0, top])
        xs = (hs - b) / a
        ax.plot(xs, hs, color=color, lw=1.5, ls="--", zorder=5)
        handles.append(Line2D([], [], color=color, lw=1.5, ls="--",
                              label=f"{side} flank fit: {repose[side]:.1f}° ± {repose[f'{side}_stderr']:.1f}°"))
    if not handles:
        handles.append(Line2D([], [], ls="", label="no flanks to fit (a tower)"))
    handles += [Line2D([], [], marker="o", ls="", color=STOP_COLORS[s], markeredgecolor="k",
                       markeredgewidth=0.4, label=f"{s} ({c})") for s, c in p.stop_counts().items() if c]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False,
              title="fits between 20 % and 80 %\nof the heap's height", title_fontsize=7, alignment="left")
    return fig


def random_figure(check: dict, *, title: str = "uniform draws"):
    """Histogram of the uniform draws with the expected count (the paper's Fig. 7).

    Parameters
    ----------
    check : dict
        Of ``granpack.measure.random_check``.
    title : str, default "uniform draws"

    Returns
    -------
    matplotlib.figure.Figure
        Not attached to pyplot: save it with ``save``, or show it in a notebook.

    Raises
    ------
    ImportError
        Without matplotlib (``pip install 'granpack[plot]'``).
    """
    _need_matplotlib()
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.2), layout="constrained")
    ax = fig.add_subplot()
    e = check["edges"]
    ax.bar(e[:-1], check["counts"], width=np.diff(e), align="edge", color="0.75", edgecolor="k")
    ax.axhline(check["n"] / len(check["counts"]), color="#D55E00", label="expected")
    ax.set_xlabel("uniform draw (dimensionless, [0, 1))")
    ax.set_ylabel("count per bin")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"{title}: chi-square {check['chi2']:.1f} on {check['dof']} dof, "
                 f"p = {check['p_value']:.2f}", fontsize=10)
    return fig


def save(fig, path, dpi: int = 150) -> Path:
    """Write a figure, complete or not at all, cropped to its content (equal-aspect axes
    otherwise leave bands of white).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
        Its suffix picks the format (png, pdf, svg, ...).
    dpi : int, default 150

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight",
                    pad_inches=0.05)
    return path


__all__ = ["packing_figure", "force_network_figure", "rigid_network_figure", "settle_figure",
           "gradation_figure", "rose_figure", "heap_figure", "random_figure", "save",
           "STOP_COLORS", "STOP_REASONS"]
