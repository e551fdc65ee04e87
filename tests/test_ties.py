"""Exact ties (SPEC 3.6): simultaneous contacts are ranked floor < wall < disk < equator, lowest
index first, and a disk never passes through what it touches nor leaves the box."""
import math

import numpy as np
import pytest

import granpack

ENGINES = [granpack.deposit, granpack.oracle.deposit]


@pytest.mark.parametrize("deposit", ENGINES)
def test_three_equal_disks_third_is_cradled(deposit):
    p = deposit([1 / 16] * 3, [0.25, 0.375, 0.3125])
    np.testing.assert_allclose(p.centers[2], [0.3125, (1 + math.sqrt(3)) / 16], rtol=0, atol=1e-15)
    assert list(p.stop) == ["floor", "floor", "cradled"]
    assert list(p.supports[2]) == [0, 1]  # fell onto both at once: the lower index supports


@pytest.mark.parametrize("deposit", ENGINES)
def test_dropped_at_wall_bound_slides_into_wall(deposit):
    p = deposit([0.125, 0.25], [0.5, 0.75])
    np.testing.assert_allclose(p.centers[1], [0.75, 0.125 + math.sqrt(0.375**2 - 0.25**2)], rtol=0,
                               atol=1e-15)
    assert p.stop[1] == "wall" and list(p.supports[1]) == [0, granpack.RIGHT_WALL]
    assert p.centers[1, 0] + p.radii[1] <= 1.0


@pytest.mark.parametrize("deposit", ENGINES)
def test_left_wall_bound_mirrors(deposit):
    p = deposit([0.125, 0.25], [0.5, 0.25])
    np.testing.assert_allclose(p.centers[1], [0.25, 0.125 + math.sqrt(0.375**2 - 0.25**2)], rtol=0,
                               atol=1e-15)
    assert p.stop[1] == "wall" and list(p.supports[1]) == [0, granpack.LEFT_WALL]


@pytest.mark.parametrize("deposit", ENGINES)
def test_exactly_on_top_of_one_is_perched_even_without_friction(deposit):
    p = deposit([0.05, 0.05], [0.5, 0.5])
    assert p.stop[1] == "perched" and list(p.supports[1]) == [0, granpack.NO_SUPPORT]
    np.testing.assert_allclose(p.centers[1], [0.5, 0.15], rtol=0, atol=1e-15)


@pytest.mark.parametrize("deposit", ENGINES)
def test_dropped_exactly_between_two_touching_disks(deposit):
    p = deposit([0.05, 0.05, 0.05], [0.3, 0.4, 0.35])
    assert p.stop[2] == "cradled" and list(p.supports[2]) == [0, 1]
    np.testing.assert_allclose(p.centers[2], [0.35, 0.05 + 0.1 * math.sin(math.pi / 3)], rtol=0, atol=1e-15)


@pytest.mark.parametrize("deposit", ENGINES)
def test_disk_touching_several_at_once_in_a_lattice(deposit):
    """A hexagonal site: the last disk ends touching four disks and is cradled by the two below."""
    r = 0.05
    h = 2 * r * math.sin(math.pi / 3)
    radii = [r] * 6
    x = [0.2, 0.3, 0.4, 0.25, 0.35, 0.3]  # row of three, two on top, then into the middle gap
    p = deposit(radii, x)
    assert list(p.stop[:3]) == ["floor"] * 3 and list(p.stop[3:5]) == ["cradled"] * 2
    np.testing.assert_allclose(p.centers[5], [0.3, r + 2 * h], rtol=0, atol=1e-15)
    assert p.stop[5] == "cradled" and list(p.supports[5]) == [3, 4]


@pytest.mark.parametrize("deposit", ENGINES)
def test_slide_off_onto_floor_at_equator_is_floor(deposit):
    """Equal disks: the arc reaches the floor exactly at the equator; floor ranks first."""
    p = deposit([0.05, 0.05], [0.5, 0.55])
    assert p.stop[1] == "floor" and list(p.supports[1]) == [0, granpack.FLOOR]
    np.testing.assert_allclose(p.centers[1], [0.6, 0.05], rtol=0, atol=1e-15)


@pytest.mark.parametrize("deposit", ENGINES)
def test_equator_then_free_fall(deposit):
    """A small disk slides off a big one past its equator and falls to the floor."""
    p = deposit([0.2, 0.02], [0.5, 0.55])
    assert p.stop[1] == "floor" and list(p.supports[1]) == [granpack.FLOOR, granpack.NO_SUPPORT]
    np.testing.assert_allclose(p.centers[1], [0.72, 0.02], rtol=0, atol=1e-15)


def test_lattice_drops_agree_with_oracle():
    """Mono disks dropped on a lattice of abscissae make exact multi-contacts constantly."""
    rng = np.random.default_rng(11)
    r = np.full(400, 0.025)
    x = np.clip(np.round(rng.uniform(0.025, 0.975, 400) / 0.025) * 0.025, 0.025, 0.975)
    for kw in (dict(theta=0.0), dict(theta=0.4), dict(walls=False)):
        p, q = granpack.deposit(r, x, **kw), granpack.oracle.deposit(r, x, **kw)
        np.testing.assert_allclose(p.centers, q.centers, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(p.supports, q.supports)
