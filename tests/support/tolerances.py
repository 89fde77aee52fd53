"""Named error budgets for the tests, each with the reason for its size.

An error is |a - b| / max(1, |b|_inf), as in the harness (reference/check/compare.py).
"""

import numpy as np

# Two double-precision evaluations of the same quantity along different operation
# orders (NE recursion vs. closed form, Lagrange, a DH twin): a few hundred ulps for
# chains of up to 7 links with quantities up to ~1e3.
ROUNDING = 1e-12

# A batch against the same samples one by one: the same operations on the same
# numbers, so equal to the last bit, allowing 1e-15 in case a vectorised sin/cos
# rounds differently from its scalar tail.
BATCH = 1e-15

# Complex-step derivatives have no subtractive cancellation: exact to rounding, so
# they are held to the same budget as any other double-precision evaluation.
COMPLEX_STEP = ROUNDING


def scaled_error(a, b) -> float:
    """max |a - b| / max(1, max |b|)."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


def half_unit_in_last_digit(printed: str) -> float:
    """Half a unit in the last printed digit of a published figure, e.g. '6.035138' -> 5e-7."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** -decimals
