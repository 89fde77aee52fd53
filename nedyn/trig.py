"""The sine and cosine of joint angles, written once for both NE drivers.

libm's ``sin`` and ``cos`` are calls the compiler cannot vectorise: in the compiled NE
kernel they cost about two thirds of a revolute body's time (15 ns a pair on this
machine, against about 1 ns for the arithmetic below in vector registers). So nedyn
computes them itself, with the algorithm of fdlibm (Sun's, as in FreeBSD's libm):

- argument reduction ``x = n pi/2 + (y0 + y1)``, |y0 + y1| <= pi/4, with pi/2 in three
  33-bit pieces and their tails (``__ieee754_rem_pio2``, all three rounds done, so no
  branch: good to about 151 bits for |x| < LIMIT);
- the kernels ``__kernel_sin`` and ``__kernel_cos`` on (y0, y1) (degree 13 and 14
  minimax polynomials, error below 2^-58 on [-pi/4, pi/4]);
- the quadrant n mod 4 chosen by arithmetic (a product by 0 or 1 and a sign), not by a
  branch, so that the same source runs on numpy arrays and compiles to vector code.

Accuracy: within 1 ulp of the correctly rounded sine and cosine (fdlibm's bound); the
tests measure it against numpy's (glibc's) over random angles and over the doubles
nearest to multiples of pi/2, where the reduction is hardest. Outside |x| < LIMIT
(1e5 rad), and for inf and nan, numpy's sin and cos are used instead. Both drivers call
these functions, so they stay bit-for-bit equal; against ``np.sin`` the last bit differs
for a few percent of angles.

``sincos(x)`` takes a float64 or complex128 array or scalar (the complex numbers of a
complex-step derivative: their real part is the float computation, bit for bit; any
other dtype goes to numpy's sin and cos); compiled code calls
``sincos`` on scalars, ``sincos_into`` on arrays, or (as ``sincos_into`` does)
``sincos_reduced`` in a vectorised loop followed by ``sincos_fixup`` for the rare angles
outside the range.
"""

from __future__ import annotations

import numpy as np

from .jit import AVAILABLE, jitable

LIMIT = 1.0e5                       # rad: beyond it, numpy's (libm's) sin and cos

_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00     # the first 33 bits of pi/2
_PIO2_1T = 6.07710050650619224932e-11    # pi/2 - _PIO2_1
_PIO2_2 = 6.07710050630396597660e-11     # the second 33 bits
_PIO2_2T = 2.02226624879595063154e-21    # pi/2 - (_PIO2_1 + _PIO2_2)
_PIO2_3 = 2.02226624871116645580e-21     # the third 33 bits
_PIO2_3T = 8.47842766036889956997e-32    # pi/2 - (_PIO2_1 + _PIO2_2 + _PIO2_3)

_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@jitable
def sincos_reduced(x):
    """(sin x, cos x) for |x| < LIMIT (float64, array or scalar); arithmetic only."""
    fn = np.rint(x * _INVPIO2)
    # x - fn pi/2 as y0 + y1, three rounds of fdlibm's reduction
    r = x - fn * _PIO2_1                 # exact: fn * _PIO2_1 has at most 53 bits, and cancels
    t = r                                # (fdlibm's first round, fn * _PIO2_1T, is superseded by the second)
    w = fn * _PIO2_2
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    t = r
    w = fn * _PIO2_3
    r = t - w
    w = fn * _PIO2_3T - ((t - r) - w)
    y0 = r - w
    y1 = (r - y0) - w
    # fdlibm's kernels on y0 + y1
    z = y0 * y0
    zz = z * z
    poly_s = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    v = z * y0
    ks = y0 - ((z * (0.5 * y1 - v * poly_s) - y1) - v * _S1)
    poly_c = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    one_hz = 1.0 - hz
    kc = one_hz + (((1.0 - one_hz) - hz) + (z * poly_c - y0 * y1))
    # the quadrant n mod 4: sin = (ks, kc, -ks, -kc)[n], cos = (kc, -ks, -kc, ks)[n]
    odd = fn - 2.0 * np.floor(0.5 * fn)                    # n mod 2
    half = np.floor(0.5 * fn)
    sign_s = 1.0 - 2.0 * (half - 2.0 * np.floor(0.5 * half))   # + for n mod 4 in (0, 1)
    half_c = np.floor(0.5 * (fn + 1.0))
    sign_c = 1.0 - 2.0 * (half_c - 2.0 * np.floor(0.5 * half_c))   # + for n mod 4 in (0, 3)
    even = 1.0 - odd
    return sign_s * (even * ks + odd * kc), sign_c * (even * kc + odd * ks)


def sincos(x):
    """(sin x, cos x) of a float64 or complex128 array or scalar, by nedyn's sine and
    cosine of the real part (numpy's outside |x| < LIMIT), so that a complex step's real
    part is the real computation bit for bit: sin(a + ib) = sin a cosh b + i cos a sinh b,
    cos(a + ib) = cos a cosh b - i sin a sinh b. Any other dtype: numpy's sin and cos.
    Compiled code gets the scalar version below."""
    x = np.asarray(x)
    if x.dtype == np.complex128:
        s, c = sincos(x.real)
        cosh, sinh = np.cosh(x.imag), np.sinh(x.imag)
        return s * cosh + 1j * (c * sinh), c * cosh - 1j * (s * sinh)
    if x.dtype != np.float64:
        return np.sin(x), np.cos(x)
    inside = np.abs(x) < LIMIT
    if inside.all():
        s, c = sincos_reduced(x)
        return (s, c) if x.ndim else (float(s), float(c))
    s, c = sincos_reduced(np.where(inside, x, 0.0))
    s, c = np.where(inside, s, np.sin(x)), np.where(inside, c, np.cos(x))
    return (s, c) if x.ndim else (float(s), float(c))


@jitable(inline=True)
def sincos_into(theta, s, c):
    """s[k], c[k] = sin, cos of theta[k], flat float64 arrays (compiled code): one loop
    that LLVM vectorises, then the fix-up of the angles outside |x| < LIMIT."""
    for k in range(theta.size):
        s[k], c[k] = sincos_reduced(theta[k])
    for k in range(theta.size):
        s[k], c[k] = sincos_fixup(theta[k], s[k], c[k])


@jitable
def sincos_fixup(x, s, c):
    """(s, c) from ``sincos_reduced(x)``, or numpy's outside |x| < LIMIT (a scalar)."""
    if abs(x) < LIMIT:
        return s, c
    return np.sin(x), np.cos(x)


if AVAILABLE:
    from numba.extending import overload

    @overload(sincos, inline="always")
    def _sincos_scalar(x):
        def impl(x):
            s, c = sincos_reduced(x)
            return sincos_fixup(x, s, c)

        return impl
