"""LMI pole regions (Chilali & Gahinet 1996): membership, characteristic, parsing, empty regions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hinf_lmi.errors import InputError
from hinf_lmi.regions import PoleRegion

#: Points closer than this to a region boundary are skipped when the characteristic is compared with membership
#: (the two tests may round differently exactly on the boundary).
BOUNDARY_SKIP = 1e-9


def _char_negative(region: PoleRegion, s: complex) -> bool:
    L, M = region.characteristic()
    F = L + s * M + np.conj(s) * M.T
    return bool(np.max(np.linalg.eigvalsh(0.5 * (F + F.conj().T))) < 0)


REGIONS = [
    PoleRegion(alpha=1.0),
    PoleRegion(radius=10.0),
    PoleRegion(radius=3.0, center=5.0),
    PoleRegion(damping=0.7),
    PoleRegion(alpha=0.5, damping=0.5, radius=20.0),
    PoleRegion(alpha=2.0, radius=4.0, center=3.0, damping=0.2),
]


@pytest.mark.parametrize("region", REGIONS, ids=lambda r: r.describe())
def test_characteristic_matches_membership(region):
    rng = np.random.default_rng(0)
    pts = rng.uniform(-25, 5, 400) + 1j * rng.uniform(-20, 20, 400)
    for s in pts:
        if abs(region.margins([s])[0]) < BOUNDARY_SKIP:
            continue
        assert _char_negative(region, s) == region.contains([s]), s


def test_membership_examples():
    r = PoleRegion(alpha=1.0, damping=0.7, radius=100.0)
    assert r.contains([-2 + 1j, -2 - 1j, -50.0])
    assert not r.contains([-0.5])            # too slow
    assert not r.contains([-1 + 5j])          # poorly damped
    assert not r.contains([-150.0])           # outside the disk
    assert list(r.contains_each([-2, -2 + 3j, -200])) == [True, False, False]
    assert (-3.0 in r) and (0.5 not in r)
    assert r.contains([])
    # a disk that crosses the imaginary axis is intersected with the open left half-plane
    assert not PoleRegion(radius=2.0, center=1.0).contains([0.5])


def test_damping_boundary():
    zeta = 0.6
    r = PoleRegion(damping=zeta)
    wn = 3.0
    inside = -zeta * 1.01 * wn + 1j * wn * math.sqrt(1 - (zeta * 1.01) ** 2)
    outside = -zeta * 0.99 * wn + 1j * wn * math.sqrt(1 - (zeta * 0.99) ** 2)
    assert r.contains([inside]) and not r.contains([outside])


def test_parse():
    r = PoleRegion.parse("alpha=1, damping=0.7, radius=3141.6")
    assert r == PoleRegion(alpha=1.0, damping=0.7, radius=3141.6)
    assert PoleRegion.parse("radius=5,center=2") == PoleRegion(radius=5.0, center=2.0)
    for bad, word in [("alpha=1,beta=2", "beta"), ("alpha", "'='"), ("alpha=x", "alpha"), ("", "empty"),
                      ("alpha=1,alpha=2", "twice")]:
        with pytest.raises(InputError, match=word):
            PoleRegion.parse(bad)


@pytest.mark.parametrize("kwargs, culprit", [
    ({}, "no constraint"),
    ({"radius": 2.0, "center": -5.0}, "right half-plane"),
    ({"radius": 2.0, "center": -2.0}, "right half-plane"),
    ({"alpha": 5.0, "radius": 2.0, "center": 3.0}, "alpha"),
    ({"alpha": -1.0}, "alpha"),
    ({"damping": 1.0}, "damping"),
    ({"damping": -0.1}, "damping"),
    ({"radius": 0.0}, "radius"),
    ({"radius": float("nan")}, "radius"),
    ({"center": 1.0, "alpha": 1.0}, "center"),
    ({"alpha": "1"}, "alpha"),
])
def test_empty_or_bad_region(kwargs, culprit):
    with pytest.raises(InputError, match=culprit) as exc:
        PoleRegion(**kwargs)
    assert "\n" not in str(exc.value)


def test_shrunk_and_scaled():
    r = PoleRegion(alpha=1.0, damping=0.7, radius=100.0)
    s = r.shrunk(1e-3)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-120, 1, 2000) + 1j * rng.uniform(-100, 100, 2000)
    assert np.all(r.contains_each(pts) | ~s.contains_each(pts))  # shrunk ⊂ region
    assert r.contains([-1.0005]) and not s.contains([-1.0005])  # strictly smaller
    w0 = 37.0
    sc = r.scaled(w0)
    assert np.array_equal(r.contains_each(pts), sc.contains_each(pts / w0))
    # without a half-plane constraint the design region gets a small stability margin
    assert PoleRegion(damping=0.5).shrunk(1e-4, scale=0.01).alpha == pytest.approx(1e-6)
