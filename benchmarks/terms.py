"""M, the Christoffel C and forward dynamics: nedyn's composite-rigid-body terms against
Pinocchio and against nedyn's former NE methods, measured in one run.

    python benchmarks/terms.py [--batch 1000] [--repeat 7]

For the UR5 and Talos reduced (32 joints, a tree), at B states: the per-state time of

- ``nedyn.inertia`` (CRBA) over the batch vs ``pinocchio.crba`` in a Python loop,
- ``nedyn.coriolis_matrix(..., method="christoffel")`` vs ``pinocchio.computeCoriolisMatrix``,
- ``nedyn.accel`` (CRBA + sparse LTL Cholesky, NE bias) vs ``pinocchio.aba``,
- and the lecture's NE methods, ``inertia(method="ne")`` (n NE passes),
  ``coriolis_matrix(method="christoffel_ne")`` (2n + 1), and the former accel (NE-column
  M and numpy's batched solve), vs the new ones (on the NE kernel in the tree).

nedyn runs on one thread (NEDYN_NUM_THREADS=1 while the figures run, unless set
otherwise; the kernel reads it at call time), as the Pinocchio loop does.

ratio = reference time / nedyn time (above 1, nedyn is faster; for the last rows, the
speed-up). Each time is the best of --repeat repeats, each repeat long enough (>= 20 ms)
to time; "spread" is (slowest - best) / best over the repeats (the machine is shared and
noisy: read ratios from one run, never compare across runs). Before timing, nedyn's
values are checked against Pinocchio's at a few states through the reference adapter.
"""

from __future__ import annotations

import argparse
import os
import platform
import timeit

import numpy as np

import nedyn
import reference
from nedyn import composite


def timed(fn, per_call: int, repeat: int) -> tuple:
    """(best seconds per state, spread) of fn, one call covering per_call states."""
    fn()                                                   # warm up (compilation, caches)
    once = min(timeit.repeat(fn, number=1, repeat=3))
    number = max(1, int(np.ceil(0.02 / max(once, 1e-9))))
    runs = np.array(timeit.repeat(fn, number=number, repeat=repeat)) / (number * per_call)
    return float(runs.min()), float(runs.max() / runs.min() - 1.0)


def former_accel(robot, q, qd, u):
    """accel before issue 14: M from n NE columns, the bias from one NE, numpy's solve."""
    bias = nedyn.ne(robot, q, qd, np.zeros_like(q))
    return np.linalg.solve(nedyn.inertia(robot, q, method="ne"), (u - bias)[..., None])[..., 0]


def sanity(robot, instance, q, qd, u) -> dict:
    """Scaled errors of nedyn's M, C and qdd against Pinocchio's, at the states given."""
    def err(a, b):
        return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))

    return {"M": err(nedyn.inertia(robot, q), instance.mass_matrix(q)),
            "C": err(nedyn.coriolis_matrix(robot, q, qd, method="christoffel"), instance.coriolis_matrix(q, qd)),
            "qdd": err(nedyn.accel(robot, q, qd, u), instance.forward_dynamics(q, qd, u))}


def rows(name: str, batch: int, repeat: int):
    import pinocchio as pin

    robot = nedyn.load(name).rigid_body()       # Pinocchio's aba has no friction
    rng = np.random.default_rng(0)
    Q, QD, U = rng.uniform(-1, 1, (3, batch, robot.n))
    U *= 20.0
    with reference.engine("pinocchio").load(robot, "canonical") as instance:
        checks = sanity(robot, instance, Q[:3], QD[:3], U[:3])
        model = instance.model
        # Pinocchio's coordinates of the same states (continuous joints take (cos, sin))
        PQ = [instance._config(q) for q in Q]
        PV, PU = [instance._velocity(v) for v in QD], [instance._velocity(x) for x in U]
    data = model.createData()
    label = f"{name} ({robot.n} joints)"
    crba = timed(lambda: [pin.crba(model, data, q) for q in PQ], batch, repeat)
    coriolis = timed(lambda: [pin.computeCoriolisMatrix(model, data, q, v) for q, v in zip(PQ, PV)], batch, repeat)
    aba = timed(lambda: [pin.aba(model, data, q, v, x) for q, v, x in zip(PQ, PV, PU)], batch, repeat)
    inertia = timed(lambda: nedyn.inertia(robot, Q), batch, repeat)
    christoffel = timed(lambda: nedyn.coriolis_matrix(robot, Q, QD, method="christoffel"), batch, repeat)
    accel = timed(lambda: nedyn.accel(robot, Q, QD, U), batch, repeat)
    yield f"inertia, {label}", inertia, "pinocchio.crba, Python loop", crba
    yield f"coriolis_matrix christoffel, {label}", christoffel, "pinocchio.computeCoriolisMatrix, loop", coriolis
    yield f"accel, {label}", accel, "pinocchio.aba, Python loop", aba
    yield (f"inertia, {label}", inertia, 'NE columns: inertia(method="ne")',
           timed(lambda: nedyn.inertia(robot, Q, method="ne"), batch, repeat))
    yield (f"coriolis_matrix christoffel, {label}", christoffel, 'Kawasaki, 2n+1 NE: "christoffel_ne"',
           timed(lambda: nedyn.coriolis_matrix(robot, Q, QD, method="christoffel_ne"), batch, repeat))
    yield (f"accel, {label}", accel, "former accel: NE-column M, numpy solve",
           timed(lambda: former_accel(robot, Q, QD, U), batch, repeat))
    print(f"check against Pinocchio at 3 states of {name}: "
          + ", ".join(f"{k} {v:.1e}" for k, v in checks.items()))


def section(batch: int, repeat: int) -> None:
    """Print the model terms' table, nedyn on one thread (NEDYN_NUM_THREADS=1 while it runs,
    unless the caller set it)."""
    previous = os.environ.get("NEDYN_NUM_THREADS")
    os.environ["NEDYN_NUM_THREADS"] = previous or "1"
    try:
        print(f"numba: {'on' if composite.COMPILED else 'off'}; NEDYN_NUM_THREADS={os.environ['NEDYN_NUM_THREADS']}; "
              f"batch {batch}; best of {repeat} repeats; times per state")
        table = []
        for name in ("ur5", "talos_reduced"):
            table.extend(rows(name, batch, repeat))
    finally:
        if previous is None:
            del os.environ["NEDYN_NUM_THREADS"]
    print()
    print(f"  {'nedyn figure':<54} {'nedyn':>9} {'spread':>7}   {'reference':<40} {'time':>9} {'spread':>7} "
          f"{'ratio':>7}")
    for label, (ours, our_spread), peer, (theirs, their_spread) in table:
        print(f"  {label:<54} {ours * 1e6:>7.2f}us {our_spread:>6.0%}   {peer:<40} {theirs * 1e6:>7.2f}us "
              f"{their_spread:>6.0%} {theirs / ours:>7.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=1000, help="states per call (default 1000)")
    parser.add_argument("--repeat", type=int, default=7, help="repeats per figure; the best is kept (default 7)")
    args = parser.parse_args()
    from reference.check import output
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}")
    print("versions: " + ", ".join(f"{k} {v}" for k, v in output.versions().items()))
    section(args.batch, args.repeat)


if __name__ == "__main__":
    main()
