"""The closed forms' own atan2, sin and cos (native/trig.hpp) against libm's (numpy's).

They are within 1 ulp of libm's on every argument here, return libm's own value at the
special arguments (zeros, infinities, NaN, huge), and their four-lane form gives the scalar
form's bits.
"""
import numpy as np
import pytest

from dh_kinematics import _native as _k


def ulps(a, b):
    """Distance in units in the last place between float64 arrays a and b (NaN = NaN: 0)."""
    ia, ib = (np.asarray(v, dtype=np.float64).view(np.int64) for v in (a, b))
    # order the bit patterns as the doubles: negatives mirrored below zero
    ia = np.where(ia < 0, np.iinfo(np.int64).min - ia, ia)
    ib = np.where(ib < 0, np.iinfo(np.int64).min - ib, ib)
    d = np.abs(ia.astype(object) - ib.astype(object)).astype(np.float64)
    return np.where(np.isnan(a) & np.isnan(b), 0.0, d)


def magnitudes(rng, n, spread):
    """n random doubles of both signs, their exponents spread over +-spread binades."""
    return rng.uniform(-1, 1, n) * np.exp2(rng.uniform(-spread, spread, n))


def test_atan2_within_one_ulp_of_libm():
    rng = np.random.default_rng(11)
    n = 400_000
    y = np.concatenate([rng.uniform(-1, 1, n), magnitudes(rng, n, 60), rng.uniform(-1, 1, n)])
    x = np.concatenate([rng.uniform(-3, 3, n), magnitudes(rng, n, 60), 1e-9 * y[:n]])
    vec, sca = _k.trig_atan2(y, x)
    assert ulps(vec, np.arctan2(y, x)).max() <= 1
    assert np.array_equal(vec.view(np.int64), sca.view(np.int64))
    # the interval edges of the reduction (t = 7/16, 11/16, 1) and the octant edges
    t = np.array([7 / 16, 11 / 16, 1.0, 0.5, 0.0])
    t = np.concatenate([np.nextafter(t, -1), t, np.nextafter(t, 2)])
    for yy, xx in ((t, np.ones_like(t)), (np.ones_like(t), t), (t, -np.ones_like(t)),
                   (-t, -np.ones_like(t)), (np.ones_like(t), -t)):
        assert ulps(_k.trig_atan2(yy, xx)[0], np.arctan2(yy, xx)).max() <= 1


def test_atan2_special_arguments_are_libms():
    v = np.array([0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, 1e-310, -5e-324, 1e300,
                  1.7e308, 3.0])
    y, x = (a.ravel() for a in np.meshgrid(v, v))
    vec, sca = _k.trig_atan2(y, x)
    want = np.arctan2(y, x)
    both_nan = np.isnan(vec) & np.isnan(want)
    ordinary = np.isin(y, [1.0, -1.0, 3.0]) & np.isin(x, [1.0, -1.0, 3.0])
    assert np.all(both_nan | (vec.view(np.int64) == want.view(np.int64)) | ordinary)
    assert ulps(vec[ordinary], want[ordinary]).max() <= 1
    assert np.array_equal(np.isnan(sca), np.isnan(want))


def test_sincos_within_one_ulp_of_libm():
    rng = np.random.default_rng(12)
    n = 400_000
    x = np.concatenate([rng.uniform(-4, 4, n), rng.uniform(-100, 100, n),
                        rng.uniform(-8e5, 8e5, n), magnitudes(rng, n, 40)])
    # next to multiples of pi / 2, where x - k pi / 2 cancels most
    k = np.arange(-200_000, 200_001, 3, dtype=np.float64) * (np.pi / 2)
    x = np.concatenate([x, k, np.nextafter(k, np.inf), np.nextafter(k, -np.inf)])
    vs, vc, ss, sc = _k.trig_sincos(x)
    assert ulps(vs, np.sin(x)).max() <= 1
    assert ulps(vc, np.cos(x)).max() <= 1
    assert np.array_equal(vs.view(np.int64), ss.view(np.int64))
    assert np.array_equal(vc.view(np.int64), sc.view(np.int64))


@pytest.mark.filterwarnings('ignore:invalid value encountered')
@pytest.mark.parametrize('x', [0.0, -0.0, 1e-300, 1e6, -3e9, 1e300, np.inf, -np.inf, np.nan])
def test_sincos_special_arguments_are_libms(x):
    # a lane outside the reduction's range sends its block of four to the scalar form
    xs = np.array([x, 0.5, -0.5, 2.0, x])
    vs, vc, _, _ = _k.trig_sincos(xs)
    for got, want in ((vs, np.sin(xs)), (vc, np.cos(xs))):
        assert np.all((np.isnan(got) & np.isnan(want)) | (ulps(got, want) <= 1))
    if abs(x) >= 1e6 or not np.isfinite(x):            # libm's own value
        assert np.array_equal(vs[[0, 4]], np.sin(xs[[0, 4]]), equal_nan=True)
