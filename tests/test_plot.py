"""Every figure function runs on small and 10^4-disk inputs and writes a non-empty PNG; nothing
imports matplotlib unless it draws."""
import subprocess
import sys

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
