"""The frame warns when a disk moves more than its radius (outside the linear range), and result
objects print in one short line."""
import warnings

import pytest

import granpack
from granpack import frame, loads, sweep


def test_large_displacement_warns():
    m = granpack.pack(100, "M", theta=0.4, seed=0)
    with pytest.warns(frame.FrameWarning, match=r"frame displacement of disk \d+ is .* times its radius"):
        frame.analyze(m, G=1e6, nu=0.3, P=0.01, loads=loads.fig12())
    with warnings.catch_warnings():  # the same frame, stiff enough: forces equal, no warning
        warnings.simplefilter("error")
        stiff = frame.analyze(m, G=1e12, nu=0.3, P=0.01, loads=loads.fig12())
    with pytest.warns(frame.FrameWarning, match=r"case 'push'"):
        frame.analyze_cases(m, {"weight": None, "push": loads.fig12()}, G=1e6, nu=0.3, P=0.01)
    assert stiff.u[:, :2].max() < 0.01


def test_short_reprs():
    m = granpack.pack(60, "M", theta=0.4, seed=0)
    r = frame.analyze(m, G=1e9, nu=0.3, P=0.01)
    for obj, start in ((r, "FrameResult(frame, 60 disks"), (m.contacts(), "Contacts("),
                       (m, "Packing(n=60"),
                       (sweep.from_dict({"base": {"pack": {"n": 10}}, "axes": {"pack.theta": [0, 0.2]},
                                         "seeds": 3}), "Sweep('sweep', 6 tasks: pack.theta x2, 3 seeds)")):
        text = repr(obj)
        assert text.startswith(start) and "\n" not in text and len(text) < 300, text
