"""nedyn's performance against the compiled engines, every figure in one run.

    python benchmarks/run.py [--quick] [--repeat R] [--harness] [--former REV]

Prints, in one process, with the machine, the versions and the load average:

1. the NE kernel (``benchmarks/kernel.py``): ``nedyn.ne`` over 10,000 states of the UR5
   and Talos reduced against ``pinocchio.rneaInParallel`` with 2 threads; the kernel's
   GFLOP/s (flops counted) against a numpy DGEMM measured in this run, with all threads
   and with one; one ``ne`` call on the Puma 560 against ``pinocchio.rnea``, (n,) and
   (1, n) inputs; with --former REV, the kernel of revision REV too;
2. the model terms (``benchmarks/terms.py``): ``inertia``, ``coriolis_matrix`` (Christoffel)
   and ``accel`` over 1,000 states against Pinocchio's crba, computeCoriolisMatrix and aba
   in a Python loop, and against the lecture's NE methods;
3. the toolbox: one ``ne`` and one ``coriolis_matrix`` on the Puma 560 against
   roboticstoolbox-python's ``rne`` (C) and ``coriolis``;
4. the memory of ``ne`` over 100,000 states of Talos reduced;
5. with --harness, the README's main command (``nedyn check --jobs 2 --report``) timed.

Each figure is the best of R repeats with its spread; ratio = peer time / nedyn time
(above 1, nedyn is faster). The machine is shared and noisy: read ratios within one run,
never across runs, and never use them as pass/fail tests. It needs the test extra
(``pip install -e ".[test]"``), which brings numba and the engines.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import kernel  # noqa: E402  (benchmarks/kernel.py)
import terms  # noqa: E402  (benchmarks/terms.py)

import nedyn  # noqa: E402


def toolbox(repeat: int, scale: float) -> None:
    """One state of the Puma 560 against roboticstoolbox-python."""
    import roboticstoolbox as rtb

    puma = nedyn.load("puma560")
    p560 = rtb.models.DH.Puma560()
    q, qd, qdd = np.array(puma.poses["qn"]), np.full(6, 0.3), np.full(6, 0.2)
    number = max(100, int(5000 * scale))
    ours, theirs = kernel.alternate([lambda: nedyn.ne(puma, q, qd, qdd), lambda: p560.rne(q, qd, qdd)], number,
                                    repeat)
    kernel.show("ne, one state (puma560)", ours, "roboticstoolbox rne (C)", theirs)
    ours, theirs = kernel.alternate([lambda: nedyn.coriolis_matrix(puma, q, qd), lambda: p560.coriolis(q, qd)],
                                    max(2, int(20 * scale)), repeat)
    kernel.show("coriolis_matrix, one state (puma560)", ours, "roboticstoolbox coriolis", theirs)


def memory(batch: int) -> tuple:
    """Peak memory of ne over a batch on Talos (32 joints), and the bytes of its inputs and output."""
    robot = nedyn.load("talos_reduced")
    Q, QD, QDD = np.random.default_rng(1).uniform(-1, 1, (3, batch, robot.n))
    tracemalloc.start()
    u = nedyn.ne(robot, Q, QD, QDD)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak, Q.nbytes * 3 + u.nbytes


def harness(repeat: int) -> list:
    """Seconds of the README's main command, each run into a fresh report folder."""
    times = []
    with tempfile.TemporaryDirectory(prefix="nedyn-benchmark-") as folder:
        for k in range(repeat):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "nedyn", "check", "--jobs", "2", "--report",
                            str(Path(folder) / f"report-{k}")], check=False, capture_output=True)
            times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and calls (a rough table in ~1 min)")
    parser.add_argument("--repeat", type=int, default=None, help="repeats of each figure (default 9, quick 3)")
    parser.add_argument("--harness", action="store_true", help="also time the README's main command (twice)")
    parser.add_argument("--former", default=None, metavar="REV",
                        help="also time the NE kernel of git revision REV against this tree's")
    args = parser.parse_args()
    repeat = args.repeat or (3 if args.quick else 9)
    scale = 0.25 if args.quick else 1.0
    from reference.check import output

    kernel.header()
    print("engines: " + ", ".join(f"{k} {v}" for k, v in output.versions().items()))
    print("\n== 1. the NE kernel ==")
    kernel.figures(repeat, scale, args.former)
    print("\n== 2. the model terms, batch of 1,000 ==")
    terms.section(1000, repeat)
    print("\n== 3. one state against the toolbox ==")
    print(f"  {'figure':<44} {'nedyn':>10}        {'peer':<34} {'peer':>10}          {'ratio':>6} {'median':>6}")
    toolbox(repeat, scale)
    peak, io = memory(100_000)
    print(f"\n== 4. memory ==\n  ne over 100,000 states of talos_reduced: peak {peak / 2**20:.0f} MiB, "
          f"inputs and output {io / 2**20:.0f} MiB, ratio {peak / io:.1f}")
    if args.harness:
        times = harness(2)
        print(f"\n== 5. the README's main command ==\n  nedyn check --jobs 2 --report DIR: {min(times):.1f} s best, "
              f"{statistics.median(times):.1f} s median of {len(times)}")
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
