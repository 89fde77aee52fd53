"""Compare an engine instance with nedyn, quantity by quantity, through the harness's own
comparison (reference/check/compare.py): one definition of every error, for the tests
and for `nedyn check` alike."""

import numpy as np

import nedyn
from nedyn.quantities import QUANTITIES
from reference.check.compare import compare
from reference.check.sampling import States


def states(instance, q, qd, qdd) -> States:
    """Batches q, qd, qdd (k, n) as harness states; the forces for forward dynamics are
    those of (q, qd, qdd), so the engine's answer should be qdd back."""
    q, qd, qdd = (np.atleast_2d(x) for x in (q, qd, qdd))
    u = nedyn.ne(instance.compared_robot, q, qd, qdd)
    return States(tuple(f"state #{k}" for k in range(len(q))), q, qd, qdd, u)


def errors(instance, q, qd, qdd) -> dict:
    """quantity -> worst scaled error, for every quantity the engine answers."""
    s = states(instance, q, qd, qdd)
    out = {}
    for quantity in QUANTITIES:
        record = compare(instance, quantity, s, instance.robot.name)
        if record.status != "unsupported":
            out[quantity] = record.max_rel_err
    return out


def published_errors(instance) -> dict:
    """quantity -> worst error over the states that have published figures (the harness
    asks the published engine at its own states, whatever states it is given)."""
    n = instance.robot.n
    return errors(instance, np.zeros(n), np.zeros(n), np.zeros(n))
