"""Hand-written 3-vector algebra over a batch, struct-of-arrays style.

A 3-vector is a tuple ``(x, y, z)`` whose components are numpy arrays of one
common batch shape, or plain Python floats for constants. A 3x3 matrix is a
tuple of three row tuples. Every operation is elementwise over the batch, so a
sample's result does not depend on the other samples in the batch (no BLAS
reduction reorders its sums), and works for real and complex dtypes alike
(complex inputs are needed for complex-step derivatives).

The same functions are compiled by numba for scalars (``nedyn.jit.jitable``), where a
constant matrix may also be a 3x3 array: ``m[0][0]`` reads both. This is the vocabulary
of the NE body steps (``nedyn.newton_euler``), shared by its two drivers.
"""

from __future__ import annotations

from .jit import jitable

ZERO = (0.0, 0.0, 0.0)


def const(v) -> tuple:
    """A constant 3-vector (array-like of 3 numbers) as a tuple of floats."""
    return (float(v[0]), float(v[1]), float(v[2]))


def const_matrix(m) -> tuple:
    """A constant 3x3 matrix (array-like) as a tuple of row tuples of floats."""
    return tuple(const(row) for row in m)


@jitable
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jitable
def scale(s, a):
    """s a, with s a scalar or a batch array."""
    return (s * a[0], s * a[1], s * a[2])


@jitable
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jitable
def cross(a, b):
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


@jitable
def matvec(m, v):
    """m v for a constant 3x3 matrix m."""
    return (
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    )


@jitable
def transpose(m):
    """m^T for a constant 3x3 matrix m, as row tuples."""
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2]))


@jitable
def matTvec(m, v):
    """m^T v for a constant 3x3 matrix m."""
    return matvec(transpose(m), v)


@jitable
def rotate(u, c, s, v):
    """Rot(u, theta) v by Rodrigues' formula, c = cos(theta), s = sin(theta).

    u is a constant unit axis; c and s are batch arrays.
    """
    k = (1.0 - c) * dot(u, v)
    uxv = cross(u, v)
    return (c * v[0] + s * uxv[0] + k * u[0],
            c * v[1] + s * uxv[1] + k * u[1],
            c * v[2] + s * uxv[2] + k * u[2])


@jitable
def rotate_T(u, c, s, v):
    """Rot(u, theta)^T v = Rot(u, -theta) v."""
    return rotate(u, c, -s, v)

