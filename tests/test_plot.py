"""Every figure function runs on small and 10^4-disk inputs and writes a non-empty PNG; nothing
imports matplotlib unless it draws."""
import subprocess
import sys

import numpy as np
import pytest

import granpack
from granpack import frame, loads, measure, plot

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module", params=[100, 10_000], ids=["small", "1e4"])
def case(request):
    n = request.param
    p = granpack.pack(n, "M", r_max=0.15 if n == 100 else 0.012, theta=0.4, seed=0)
    return p, frame.analyze(p, G=1e6, nu=0.3, P=0.01, loads=loads.fig12())


def figures(p, res):
    return {
        "packing": plot.packing_figure(p),
        "size": plot.packing_figure(p, color_by="size"),
        "axial": plot.force_network_figure(p, res, quantity="N"),
        "shear": plot.force_network_figure(p, res, quantity="V"),
        "gradation": plot.gradation_figure(granpack.gradation.M, 0.15, p.radii),
        "rose": plot.rose_figure(measure.fabric(p)),
        "random": plot.random_figure(measure.random_check(p.draws)),
        "heap": plot.heap_figure(p, measure.angle_of_repose(p)),
    }


def test_every_figure_writes_a_png(case, tmp_path):
    p, res = case
    for name, fig in figures(p, res).items():
        path = plot.save(fig, tmp_path / f"{name}.png", dpi=60)
        data = path.read_bytes()
        assert data[:8] == PNG and len(data) > 2000, name
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(f"{k}.png" for k in figures(p, res))


def test_bad_figure_arguments(case):
    p, res = case
    with pytest.raises(ValueError, match="color_by"):
        plot.packing_figure(p, color_by="speed")
    with pytest.raises(ValueError, match="quantity"):
        plot.force_network_figure(p, res, quantity="M")


def test_matplotlib_is_not_imported_without_drawing():
    code = ("import sys, granpack\nfrom granpack import frame, measure\n"
            "p = granpack.pack(200, 'G', theta=0.4, seed=0)\n"
            "frame.analyze(p, G=1e6, nu=0.3, P=0.01); measure.summary(p)\n"
            "assert 'matplotlib' not in sys.modules, 'matplotlib was imported'\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def _legend_texts(fig):
    ax = fig.axes[0]
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_force_network_keys_and_members(case):
    p, res = case
    from matplotlib.collections import LineCollection

    for q in ("N", "V"):
        fig = plot.force_network_figure(p, res, quantity=q)
        ax = fig.axes[0]
        lines = [c for c in ax.collections if isinstance(c, LineCollection)]
        drawn = sum(len(c.get_segments()) for c in lines)
        texts = _legend_texts(fig)
        big = abs(getattr(res, q)).max()
        assert any(t == f"|{q}| = {big:.3g}" for t in texts)  # the width key ends at the largest force
        assert any(t.startswith("applied loads on") and "total Fx = -0.5, Fy = -1" in t for t in texts)
        assert "length units" in ax.get_xlabel() and "length units" in ax.get_ylabel()
        if res.n_members <= plot.ALL_MEMBERS_UP_TO:
            assert drawn == res.n_members and f"all {res.n_members} members drawn" in ax.get_title()
        else:  # thinned, and the title says by which rule
            assert drawn < res.n_members and "2 % of the largest" in ax.get_title()
            assert f"{drawn} of {res.n_members} members drawn" in ax.get_title()
    assert {"compression (N < 0)", "tension (N > 0)"} <= set(_legend_texts(plot.force_network_figure(p, res)))
    shear = plot.force_network_figure(p, res, quantity="V")
    assert {"V > 0", "V < 0"} <= set(_legend_texts(shear))
    assert "sign convention" in shear.axes[0].get_legend().get_title().get_text()


def test_packing_figure_boundaries_window_palette(case):
    p, _ = case
    from matplotlib.patches import Rectangle

    fig = plot.packing_figure(p, window=(0.1, 0.9, 0.0, 0.5))
    ax = fig.axes[0]
    rects = [a for a in ax.patches if isinstance(a, Rectangle)]
    hatched = [r for r in rects if r.get_hatch()]
    assert len(hatched) == 3  # floor and two walls
    win = [r for r in rects if r.get_linestyle() == "--"]
    assert len(win) == 1 and win[0].get_bbox().bounds == (0.1, 0.0, 0.8, 0.5)
    assert "measuring window" in _legend_texts(fig)
    okabe_ito = {"#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#BBBBBB"}
    assert set(plot.STOP_COLORS.values()) <= okabe_ito and len(set(plot.STOP_COLORS.values())) == len(granpack.STOP_REASONS)


def test_gradation_rose_heap_figures(case):
    p, _ = case
    g = plot.gradation_figure(granpack.gradation.M, 0.15, p.radii)
    assert g.axes[0].get_xscale() == "log" and "log scale" in g.axes[0].get_xlabel()
    fab = measure.fabric(p)
    rose = plot.rose_figure(fab)
    caption = " ".join(t.get_text() for t in rose.texts)
    assert "a = 2 (F1 - F2)" in caption and "contacts per 10° bin" in caption
    k = int(np.argmin(fab["histogram"]))  # radial labels sit along the emptiest bin
    assert abs(rose.axes[0].get_rlabel_position() - np.degrees(fab["edges"][k:k + 2].mean())) < 1e-9
    heap = granpack.pack(1500, "S", r_max=0.01, walls=False, drop_window=(0.45, 0.55), seed=0)
    rep = measure.angle_of_repose(heap)
    fig = plot.heap_figure(heap, rep)
    texts = _legend_texts(fig)
    assert any(t.startswith(f"left flank fit: {rep['left']:.1f}°") for t in texts)
    assert any(t.startswith(f"right flank fit: {rep['right']:.1f}°") for t in texts)
    assert 50 < rep["left"] < 65 and 50 < rep["right"] < 65  # a frictionless heap near 60 degrees


def test_a_packing_shows_itself_in_a_notebook(monkeypatch):
    """Issue 18: Jupyter calls _repr_png_; without matplotlib it returns None and the one-line
    repr stands in."""
    p = granpack.pack(40, "S", seed=1)
    png = p._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000
    assert "\n" not in repr(p) and repr(p).startswith("Packing(n=40")
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kw):
        if name.startswith("matplotlib"):
            raise ImportError("no matplotlib here")
        return real_import(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    monkeypatch.delitem(__import__("sys").modules, "granpack.plot", raising=False)
    assert p._repr_png_() is None
