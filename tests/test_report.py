"""bench/report.py --quick: every stage writes its figure and table, with sane numbers."""
import importlib.util
import re
import sys
from pathlib import Path

import pytest

REPORT = Path(__file__).resolve().parent.parent / "bench" / "report.py"


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location("granpack_bench_report", REPORT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    yield mod
    del sys.modules[spec.name]


def numbers(md, column, method_prefix):
    """The values of one column of the report table, for rows whose method starts so."""
    lines = [ln for ln in md.splitlines() if ln.startswith("| ")]
    head = [h.strip() for h in lines[0].strip("|").split("|")]
    k = head.index(column)
    out = []
    for ln in lines[1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if cells[0].startswith(method_prefix):
            out.append(float(cells[k].replace(",", "")))
    return out


def test_quick_report_writes_every_stage(report, tmp_path):
    # a stage added through the registry is run and written like the built-in ones
    @report.stage("dummy")
    def dummy(quick):
        return report.Stage(title="dummy", rows=[dict(method="m", n=1, time=1e-3, err=1e-9),
                                                 dict(method="m", n=2, time=2e-3, err=0.0)],
                            metrics=[("err", "error")])
    try:
        assert report.main(["--quick", "--out", str(tmp_path)]) == 0
    finally:
        del report.STAGES["dummy"]
    for name in ("deposition", "frame", "dummy"):
        png, md = tmp_path / f"report-{name}.png", tmp_path / f"report-{name}.md"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        text = md.read_text()
        assert "python bench/report.py --quick" in text and re.search(r"\d{4}-\d\d-\d\d", text)
        assert "cores" in text  # the machine
    index = (tmp_path / "report.md").read_text()
    assert all(f"report-{s}.png" in index for s in ("deposition", "frame", "dummy"))
    assert not list(tmp_path.glob("*.tmp"))
    dep = (tmp_path / "report-deposition.md").read_text()
    # an exact deposit: agrees with the oracle, no overlap beyond rounding, and every recorded
    # support touches within the tie tolerance of SPEC 3.6 (1e-12 of the scene's extent, here
    # about its width, over r_i + r_j >= 0.04)
    assert numbers(dep, "N", "C++ engine") == [200] * 3 + [1000] * 3  # theta 0.4, 0, periodic
    width = report.square_scene(1_000)[2]
    for col, bound in (("deviation", 1e-12), ("overlap", 1e-12), ("gap", 2e-12 * width / 0.04)):
        vals = numbers(dep, col, "C++ engine")
        assert len(vals) == 6 and max(vals) <= bound, (col, vals)
    fr = (tmp_path / "report-frame.md").read_text()
    bwd = numbers(fr, "backward", "LDLT")
    assert bwd and max(bwd) <= 1e-15
    cg = numbers(fr, "residual", "CG Jacobi")
    assert len(cg) == 2 * 2 * 5 and max(cg) > 1e-8 > min(cg)  # the tolerance sweep is a curve


def test_stability_joins_when_it_exists(report):
    has = importlib.util.find_spec("granpack.stability") is not None
    assert ("stability" in report.STAGES) == has


def test_unknown_stage_is_refused(report, tmp_path, capsys):
    with pytest.raises(SystemExit):
        report.main(["--quick", "--stages", "nonsense", "--out", str(tmp_path)])
    assert "unknown stage" in capsys.readouterr().err
