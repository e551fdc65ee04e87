"""Bad parameters found by fuzzing: each is a ValueError naming the parameter and its value
(never a TypeError, a MemoryError or a silent NaN)."""
import dataclasses
import json
import math
import re

import numpy as np
import pytest

import granpack
from granpack import contacts as gc
from granpack import measure


@pytest.fixture(scope="module")
def q():
    return granpack.pack(200, "S", theta=0.4, seed=1)


@pytest.fixture(scope="module")
def heap():
    return granpack.pack(1500, "S", r_max=0.005, theta=0.4, walls=False,
                         drop_window=(0.49, 0.51), seed=3)


# -- angle_of_repose(band) -------------------------------------------------------------------
@pytest.mark.parametrize("band", [None, "ab", (0.8, 0.2), (math.nan, 0.8), (0.2, math.nan),
                                  (0.1, 0.5, 0.8), (0.5,), (0.3, 0.3), (-0.1, 0.5), (0.5, 1.5),
                                  (0.2, math.inf), 0.5, {0.2, 0.8}, ("0.2", "0.8"), (True, 0.5)])
def test_angle_of_repose_refuses_a_bad_band(q, band):
    with pytest.raises(ValueError, match=r"^band must be .*got " + re.escape(repr(band))):
        measure.angle_of_repose(q, band=band)


def test_angle_of_repose_takes_any_good_pair(heap):
    ref = measure.angle_of_repose(heap)
    for band in ([0.2, 0.8], np.array([0.2, 0.8]), (np.float32(0.2), np.float64(0.8))):
        assert measure.angle_of_repose(heap, band=band)["mean"] == pytest.approx(ref["mean"], rel=1e-6)
    assert math.isfinite(measure.angle_of_repose(heap, band=(0, 1))["mean"])


# -- bins ------------------------------------------------------------------------------------
@pytest.mark.parametrize("bins", [10**12, 10**9, measure.MAX_BINS + 1])
def test_fabric_and_random_check_refuse_too_many_bins(q, bins):
    with pytest.raises(ValueError, match=rf"bins must be <= {measure.MAX_BINS}.*got {bins}"):
        measure.fabric(q, bins=bins)
    with pytest.raises(ValueError, match=rf"bins must be <= {measure.MAX_BINS}.*got {bins}"):
        measure.random_check(q.draws, bins=bins)


def test_the_largest_bins_still_work(q):
    assert measure.fabric(q, bins=measure.MAX_BINS)["histogram"].size == measure.MAX_BINS
    assert measure.random_check(q.draws, bins=measure.MAX_BINS)["counts"].sum() == q.draws.size


# -- contacts= -------------------------------------------------------------------------------
def _funcs():
    return [measure.coordination, measure.rattlers, measure.fabric,
            lambda p, contacts: measure.summary(p, contacts=contacts)]


def _replace(c, **kw):
    return dataclasses.replace(c, **kw)


def test_measurements_refuse_contacts_that_are_not_contacts(q):
    for bad in ("x", 3, q.centers, {"i": [0]}):
        for f in _funcs():
            with pytest.raises(ValueError, match=r"^contacts must be a granpack.contacts.Contacts"):
                f(q, contacts=bad)


def test_measurements_refuse_the_contacts_of_another_packing(q):
    other = granpack.pack(300, "S", theta=0.4, seed=2)
    for f in _funcs():
        with pytest.raises(ValueError, match=r"^contacts\[\d+\].*contacts of another packing"):
            f(other, contacts=q.contacts())
        with pytest.raises(ValueError, match=r"^contacts\[\d+\]: i = \d+ is not a disk"):
            f(q, contacts=other.contacts())  # more disks than q has


def test_validate_for_names_the_first_bad_contact(q):
    c = q.contacts()
    k = int(np.flatnonzero(c.j >= 0)[5])
    cases = [
        (_replace(c, i=c.i[:-1]), r"^contacts: i, j, normal and gap must have shapes"),
        (_replace(c, gap=np.zeros((len(c), 2))), r"^contacts: i, j, normal and gap"),
        (_replace(c, i=c.i.astype(float)), r"^contacts.i must be an array of integers"),
        (_replace(c, normal=np.array(["a"] * len(c))), r"^contacts.normal must be an array of numbers"),
        (_replace(c, i=np.where(np.arange(len(c)) == k, -1, c.i)), rf"^contacts\[{k}\]: i = -1 is not a disk"),
        (_replace(c, j=np.where(np.arange(len(c)) == k, q.n, c.j)), rf"^contacts\[{k}\]: j = {q.n} "),
        (_replace(c, j=np.where(np.arange(len(c)) == k, c.i, c.j)), rf"^contacts\[{k}\]: j = "),
        (_replace(c, j=np.where(np.arange(len(c)) == k, -7, c.j)), rf"^contacts\[{k}\]: j = -7 "),
        (_replace(c, normal=np.where(np.arange(len(c))[:, None] == k, np.nan, c.normal)),
         rf"^contacts\[{k}\]: normal = \[nan, nan\] .*not a finite unit vector"),
        (_replace(c, normal=np.where(np.arange(len(c))[:, None] == k, 2 * c.normal, c.normal)),
         rf"^contacts\[{k}\]: normal = .*not a finite unit vector"),
        (_replace(c, normal=np.where(np.arange(len(c))[:, None] == k, -c.normal, c.normal)),
         rf"^contacts\[{k}\] \(disk \d+ with disk \d+\).*contacts of another packing"),
        (_replace(c, gap=np.where(np.arange(len(c)) == k, np.inf, c.gap)), rf"^contacts\[{k}\]: gap = inf"),
        (_replace(c, gap=np.where(np.arange(len(c)) == k, c.gap + 1e-6, c.gap)),
         rf"^contacts\[{k}\] \(disk \d+ with disk \d+\) records gap"),
    ]
    for bad, match in cases:
        with pytest.raises(ValueError, match=match):
            gc.validate_for(q, bad)
    with pytest.raises(ValueError, match=r"^frame contacts\["):
        gc.validate_for(q, cases[4][0], name="frame contacts")


def test_validate_for_refuses_wall_contacts_without_walls():
    p = granpack.pack(200, "S", theta=0.4, seed=1)  # walls on: it has wall contacts
    c = p.contacts()
    k = int(np.flatnonzero(c.j == granpack.packing.LEFT_WALL)[0])
    open_floor = granpack.Packing(p.centers, p.radii, p.stop_code,
                                  np.where(p.supports <= -2, -4, p.supports),
                                  dict(p.params, walls=False))
    with pytest.raises(ValueError, match=rf"^contacts\[{k}\]: j = -2 .*walls are off"):
        gc.validate_for(open_floor, c)


@pytest.mark.parametrize("kw", [dict(), dict(walls=False), dict(periodic=True)])
def test_validate_for_accepts_what_find_gives(kw):
    p = granpack.pack(400, "G", r_max=0.02, theta=0.4, seed=4, **kw)
    for tol in (None, 1e-3, 1.0):
        c = p.contacts(tol)
        v = gc.validate_for(p, c)
        for a, b in zip((c.i, c.j, c.normal, c.gap), (v.i, v.j, v.normal, v.gap)):
            np.testing.assert_array_equal(a, b)
    empty = gc.Contacts(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0))
    assert len(gc.validate_for(p, empty)) == 0
    np.testing.assert_array_equal(measure.coordination(p, contacts=p.contacts())["per_disk"],
                                  measure.coordination(p)["per_disk"])


# -- params['contact_tol'], params['drop_window'] -------------------------------------------
BAD_TOL = [-5, 10, math.nan, math.inf, "x", None, True, [1e-9]]
BAD_WINDOW = [[math.nan, 1.0], [0, math.inf], [5], {"a": 1}, "ab", [0.6, 0.4], [0, 1, 2],
              [[0, 1]], ["0", "1"], np.array(0.5), np.array([[0.0, 1.0]])]


def _rebuild(p, **params):
    return granpack.Packing(p.centers, p.radii, p.stop_code, p.supports, dict(p.params, **params))


@pytest.mark.parametrize("value", BAD_TOL)
def test_packing_refuses_a_bad_contact_tol(q, value):
    with pytest.raises(ValueError, match=r"^Packing: params\['contact_tol'\] must .*got " + re.escape(repr(value))):
        _rebuild(q, contact_tol=value)


@pytest.mark.parametrize("value", BAD_WINDOW)
def test_packing_refuses_a_bad_drop_window(q, value):
    with pytest.raises(ValueError, match=r"^Packing: params\['drop_window'\] must .*got " + re.escape(repr(value))):
        _rebuild(q, drop_window=value)


def test_packing_keeps_good_contact_tol_and_drop_window(q):
    p = _rebuild(q, contact_tol=np.float64(1e-3), drop_window=(0.25, 0.25))
    assert p.contact_tol == 1e-3 and p.params["drop_window"] == [0.25, 0.25]
    assert _rebuild(q, drop_window=np.array([0.1, 0.9])).params["drop_window"] == [0.1, 0.9]
    assert _rebuild(q, contact_tol=0, drop_window=None).params["drop_window"] is None
    assert _rebuild(q, contact_tol=1).contact_tol == 1.0


def _write_npz(path, p, params):
    np.savez(path, centers=p.centers, radii=p.radii, stop_code=p.stop_code, supports=p.supports,
             params=json.dumps(params))


@pytest.mark.parametrize("key, value", [("contact_tol", -5), ("contact_tol", 10), ("contact_tol", "x"),
                                        ("drop_window", [None, 1.0]), ("drop_window", [0, 1e400]),
                                        ("drop_window", [5]), ("drop_window", {"a": 1})])
def test_load_refuses_bad_params_naming_them(tmp_path, q, key, value):
    params = dict(q.params, **{key: value})
    _write_npz(tmp_path / "p.npz", q, params)
    with pytest.raises(ValueError, match=rf"p.npz.*params\['{key}'\]"):
        granpack.Packing.load(tmp_path / "p.npz")
    # a CSV's checksum covers the rows, not the params line: edit that line only
    q.save(tmp_path / "p.csv")
    lines = (tmp_path / "p.csv").read_text().split("\n")
    lines[0] = "# granpack packing; params = " + json.dumps(params)
    (tmp_path / "p.csv").write_text("\n".join(lines))
    with pytest.raises(ValueError, match=rf"p.csv.*params\['{key}'\]"):
        granpack.Packing.load(tmp_path / "p.csv")


def test_every_packing_the_package_makes_still_loads(tmp_path):
    c = np.array([[0.1, 0.1], [0.3, 0.1], [0.2, 0.1 + 0.2 * np.sqrt(0.75)]])
    made = [granpack.pack(300, "S", theta=0.4, seed=1),
            granpack.pack(300, "S", theta=0.4, walls=False, drop_window=(0.4, 0.6), seed=1),
            granpack.pack(300, "S", r_max=0.02, theta=0.4, periodic=True, seed=1),
            granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5),
            granpack.Packing.from_arrays(c, np.full(3, 0.1), width=0.4, contact_tol=1e-4)]
    for k, p in enumerate(made):
        for suffix in (".npz", ".csv"):
            back = granpack.Packing.load(p.save(tmp_path / f"p{k}{suffix}"))
            assert back == p and back.contact_tol == p.contact_tol
            assert back.params.get("drop_window") == p.params.get("drop_window")
        assert p.first(p.n // 2).n == p.n // 2


def test_pack_settle_must_be_a_rotation_name():
    # np.array("free") compared equal to "free" and passed, then failed naming rotation
    for bad in (np.array("free"), "rolling", 1, True):
        with pytest.raises(ValueError, match=r"settle must be None, 'locked' or 'free', got"):
            granpack.pack(20, "S", theta=0.4, seed=1, settle=bad)
