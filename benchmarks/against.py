"""nedyn's own figures, this tree against an earlier commit, measured alternately.

    python benchmarks/against.py REV [--rounds 5]

Checks REV out into a temporary git worktree and times the same figures (batched ``ne``,
``inertia``, ``coriolis_matrix``, ``accel`` on the UR5 and Talos, one Puma 560 state) in
REV and in this tree, one process after the other, ``--rounds`` times; prints the best of
each and the ratio this/REV in time (below 1, this tree is faster). Alternating cancels
most of a shared machine's drift, which a table made at another time cannot.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import timeit

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def figures() -> dict:
    """Seconds per state (or per call) of each figure, best of five."""
    import numpy as np

    import nedyn

    out = {}
    for name in ("ur5", "talos_reduced"):
        robot = nedyn.load(name).rigid_body()
        Q, QD, QDD = np.random.default_rng(0).uniform(-1, 1, (3, 10_000, robot.n))
        nedyn.coriolis_matrix(robot, Q[:2], QD[:2], method="christoffel")      # compile first
        for label, fn, count in (
                ("ne, batch of 10,000", lambda: nedyn.ne(robot, Q, QD, QDD), 10_000),
                ("inertia, batch of 1,000", lambda: nedyn.inertia(robot, Q[:1000]), 1000),
                ("coriolis_matrix, batch of 1,000",
                 lambda: nedyn.coriolis_matrix(robot, Q[:1000], QD[:1000], method="christoffel"), 1000),
                ("accel, batch of 1,000", lambda: nedyn.accel(robot, Q[:1000], QD[:1000], QDD[:1000]), 1000)):
            out[f"{label}, per state ({name})"] = min(timeit.repeat(fn, number=1, repeat=5)) / count
    puma = nedyn.load("puma560")
    q, qd, qdd = puma.poses["qn"], np.full(6, 0.3), np.full(6, 0.2)
    out["ne, one state (puma560)"] = min(timeit.repeat(lambda: nedyn.ne(puma, q, qd, qdd), number=2000, repeat=5)) / 2000
    return out


def _measure(tree: str) -> dict:
    run = subprocess.run([sys.executable, os.path.abspath(__file__), "--figures"], cwd=tree, check=True,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": tree})
    return json.loads(run.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", nargs="?", help="the commit to compare with (e.g. HEAD~3)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--figures", action="store_true", help=argparse.SUPPRESS)   # one measurement, as JSON
    args = parser.parse_args()
    if args.figures:
        print(json.dumps(figures()))
        return
    if not args.rev:
        parser.error("give the commit to compare with")
    with tempfile.TemporaryDirectory(prefix="nedyn-against-") as folder:
        other = os.path.join(folder, "tree")
        subprocess.run(["git", "-C", HERE, "worktree", "add", "--detach", other, args.rev], check=True,
                       capture_output=True)
        try:
            theirs, ours = [], []
            for _ in range(args.rounds):
                theirs.append(_measure(other))
                ours.append(_measure(HERE))
        finally:
            subprocess.run(["git", "-C", HERE, "worktree", "remove", "--force", other], check=False)
    print(f"{'figure':<58} {args.rev:>12} {'this tree':>12} {'this/' + args.rev:>12}")
    for key in ours[0]:
        before, after = min(r[key] for r in theirs), min(r[key] for r in ours)
        print(f"{key:<58} {before * 1e6:>10.2f}us {after * 1e6:>10.2f}us {after / before:>12.2f}")


if __name__ == "__main__":
    main()
