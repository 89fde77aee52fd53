"""nedyn.trig: the NE drivers' sine and cosine, against an exact reference and numpy's."""

from __future__ import annotations

import decimal
from decimal import Decimal

import numpy as np
import pytest
from hypothesis import given, strategies as st

from nedyn import jit, trig

_PRECISION = 90               # digits: |x| < 1e5 and doubles come within 2^-62 of a multiple of pi/2


def _pi() -> Decimal:
    """pi to the context's precision (the decimal module's documented recipe)."""
    decimal.getcontext().prec += 2
    three = Decimal(3)
    lasts, t, s, n, na, d, da = 0, three, 3, 1, 0, 0, 24
    while s != lasts:
        lasts = s
        n, na = n + na, na + 8
        d, da = d + da, da + 32
        t = (t * n) / d
        s += t
    decimal.getcontext().prec -= 2
    return +s


def _series(term: Decimal, r2: Decimal, k: int) -> Decimal:
    """The Taylor series of sin (term = r, k = 1) or cos (term = 1, k = 0), summed until
    a term no longer changes the sum."""
    total = Decimal(0)
    while term != 0:
        total, last = total + term, total
        if total == last:
            break
        term = -term * r2 / ((k + 1) * (k + 2))
        k += 2
    return total


def exact_sincos(x: float) -> tuple:
    """sin x and cos x of the double x, correctly rounded (x reduced by pi/2 to 90 digits,
    then Taylor series)."""
    with decimal.localcontext() as context:
        context.prec = _PRECISION
        half_pi = _pi() / 2
        value = Decimal(x)                              # exact
        n = int((value / half_pi).to_integral_value(rounding=decimal.ROUND_HALF_EVEN))
        r = value - n * half_pi
        r2 = r * r
        s, c = _series(r, r2, 1), _series(Decimal(1), r2, 0)
        s, c = (s, c, -s, -c)[n % 4], (c, -s, -c, s)[n % 4]
        return float(s), float(c)


def ulps(value, exact) -> np.ndarray:
    """|value - exact| in units in the last place of exact."""
    value, exact = np.asarray(value), np.asarray(exact)
    return np.abs(value - exact) / np.spacing(np.abs(exact))


def hard_angles() -> np.ndarray:
    """The doubles nearest to k pi/2 (k < 2000) and their neighbours, where the reduction
    cancels the most, and a spread of ordinary angles."""
    k = np.arange(-2000, 2001)
    nearest = k * (np.pi / 2)
    rng = np.random.default_rng(3)
    return np.unique(np.concatenate([nearest, np.nextafter(nearest, np.inf), np.nextafter(nearest, -np.inf),
                                     rng.uniform(-10, 10, 600), rng.uniform(-9e4, 9e4, 300),
                                     [0.0, -0.0, 1e-300, 5e-324, 1e-9, np.pi / 4, 0.7853981633974484]]))


def test_within_one_ulp_of_the_exact_sine_and_cosine():
    x = hard_angles()
    s, c = trig.sincos(x)
    exact = np.array([exact_sincos(float(v)) for v in x])
    err_s, err_c = ulps(s, exact[:, 0]), ulps(c, exact[:, 1])
    assert err_s.max() <= 1.0 and err_c.max() <= 1.0, (x[err_s.argmax()], err_s.max(), x[err_c.argmax()],
                                                       err_c.max())
    # and numpy's (glibc's) reference is itself this close, so the two differ by at most 2 ulp
    assert ulps(np.sin(x), exact[:, 0]).max() <= 1.0


def test_close_to_numpys_over_many_angles():
    x = np.random.default_rng(5).uniform(-trig.LIMIT, trig.LIMIT, 1_000_000)
    s, c = trig.sincos(x)
    assert ulps(s, np.sin(x)).max() <= 2.0 and ulps(c, np.cos(x)).max() <= 2.0
    assert np.mean(s != np.sin(x)) < 0.25        # differ in the last bit for some angles


@pytest.mark.parametrize("x", [trig.LIMIT, -trig.LIMIT, 1e6, -3e12, 1e300, np.inf, -np.inf, np.nan])
def test_outside_the_range_it_is_numpys(x):
    with np.errstate(invalid="ignore"):           # numpy's sin(inf) is nan, with its warning
        s, c = trig.sincos(np.array([0.5, x]))
        assert np.array_equal(s[1:], np.sin([x]), equal_nan=True)
        assert np.array_equal(c[1:], np.cos([x]), equal_nan=True)
    assert (s[0], c[0]) == trig.sincos(0.5)


def test_a_complex_step_keeps_the_real_computation_bit_for_bit():
    x = np.random.default_rng(6).uniform(-20, 20, 1000)
    h = 1e-30
    s, c = trig.sincos(x + 1j * h)
    s_real, c_real = trig.sincos(x)
    assert np.array_equal(s.real, s_real) and np.array_equal(c.real, c_real)
    assert np.array_equal(s.imag, c_real * np.sinh(h)) and np.array_equal(c.imag, -s_real * np.sinh(h))
    z = np.array([2 + 0.5j, -7.1 - 1.2j])
    assert np.allclose(trig.sincos(z)[0], np.sin(z), rtol=1e-15) and np.allclose(trig.sincos(z)[1], np.cos(z))


def test_other_dtypes_get_numpys():
    x = np.array([0.1, 2.0], dtype=np.float32)
    assert np.array_equal(trig.sincos(x)[0], np.sin(x)) and trig.sincos(x)[0].dtype == np.float32


angles = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-50, 50)

if jit.AVAILABLE:
    import numba

    @numba.njit
    def _scalar(x, s, c):
        for i in range(x.size):
            s[i], c[i] = trig.sincos(x[i])

    @numba.njit(forceinline=True)
    def _vectorised(x, s, c):          # the kernel's way: a loop LLVM vectorises, then the fix-up
        for i in range(x.size):
            s[i], c[i] = trig.sincos_reduced(x[i])
        for i in range(x.size):
            s[i], c[i] = trig.sincos_fixup(x[i], s[i], c[i])


@pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed")
@given(st.lists(angles, min_size=1, max_size=70))
def test_compiled_code_computes_the_same_bits(values):
    x = np.array(values, dtype=float)
    with np.errstate(invalid="ignore"):
        s, c = trig.sincos(x)
    for fn in (_scalar, _vectorised):
        s_c, c_c = np.empty_like(x), np.empty_like(x)
        fn(x, s_c, c_c)
        assert np.array_equal(s_c, s, equal_nan=True) and np.array_equal(c_c, c, equal_nan=True)
