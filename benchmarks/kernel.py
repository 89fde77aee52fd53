"""The NE kernel near the hardware (issue 14): its figures, measured in one run.

    python benchmarks/kernel.py [--quick] [--repeat R] [--former REV]

Prints, each figure as the best and the median of R repeats (spread: (median - best) /
best), nedyn and its peer measured alternately, repeat by repeat:

- ``nedyn.ne`` over a batch of 10,000 states on the UR5 and talos_reduced against
  ``pinocchio.rneaInParallel`` with 2 threads (column-major batches, a ModelPool);
- the kernel's GFLOP/s against a DGEMM measured in this run (numpy matmul of two
  2000 x 2000 float64 matrices, 2 n^3 flops), with all threads and with one;
- one ``nedyn.ne`` call on the Puma 560 against ``pinocchio.rnea``, with (n,) and (1, n)
  inputs;
- the kernel against the former one: the modules of revision REV (default HEAD; give
  the revision before the kernel if HEAD has it) loaded from git (``git show``, which
  changes nothing) into a temporary package.

Flops are counted, not estimated: the NE steps (``nedyn.ne_steps``, ``nedyn.drives``) are
run on a number type that counts each +, -, * and negation (comparisons and sin/cos
apart), for one revolute and one prismatic body, exactly as the kernel runs them per
body and state (q + offset, the joint's motion, the forward step, the body's force, the
drive, the force and moment sent to the parent and added there; the kernel does the
last two for a root body too, into a sink).

The machine is shared and noisy: read ratios within one run, never across runs, and
never use them as pass/fail tests.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import nedyn
from nedyn import drives, ne_steps, newton_euler, vec3 as v3

ROOT = Path(__file__).resolve().parents[1]


# -- timing ---------------------------------------------------------------------------

def timed(fn, number: int) -> float:
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number


def alternate(fns, number: int, repeat: int) -> list:
    """Seconds per call of each fn, one list of repeat timings per fn, measured in turn."""
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            times[k].append(timed(fn, number))
    return times


def best_median(times) -> tuple:
    return min(times), statistics.median(times)


def show(label: str, ours, peer_label: str, theirs, unit: float = 1e6, suffix: str = "us") -> None:
    b, m = best_median(ours)
    pb, pm = best_median(theirs)
    print(f"  {label:<44} {b * unit:9.3f}{suffix} ({(m - b) / b:4.0%})   {peer_label:<34} {pb * unit:9.3f}{suffix} "
          f"({(pm - pb) / pb:4.0%})   {pb / b:6.2f} {pm / m:6.2f}")


# -- flops ----------------------------------------------------------------------------

class Counted:
    """A number that counts the arithmetic done on it (class-wide tallies)."""

    flops = 0
    compares = 0
    trig = 0

    def __init__(self, value=0.5):
        self.value = float(value)

    @staticmethod
    def _v(x):
        return x.value if isinstance(x, Counted) else float(x)

    def _op(self, value):
        Counted.flops += 1
        return Counted(value)

    def __add__(self, o):
        return self._op(self.value + self._v(o))

    def __radd__(self, o):
        return self._op(self._v(o) + self.value)

    def __sub__(self, o):
        return self._op(self.value - self._v(o))

    def __rsub__(self, o):
        return self._op(self._v(o) - self.value)

    def __mul__(self, o):
        return self._op(self.value * self._v(o))

    def __rmul__(self, o):
        return self._op(self._v(o) * self.value)

    def __neg__(self):
        return self._op(-self.value)

    def __gt__(self, o):
        Counted.compares += 1
        return Counted(self.value > self._v(o))

    def __lt__(self, o):
        Counted.compares += 1
        return Counted(self.value < self._v(o))

    @property
    def real(self):
        return self

    def cos(self):
        Counted.trig += 1
        return Counted(np.cos(self.value))

    def sin(self):
        Counted.trig += 1
        return Counted(np.sin(self.value))


def counted_body(prismatic: bool, plain: bool = True) -> tuple:
    """(flops, compares, sin/cos) of one body and one state in the compiled kernel."""
    Counted.flops = Counted.compares = Counted.trig = 0
    x = Counted
    vec = lambda: (x(0.1), x(0.2), x(0.3))   # noqa: E731 (state-dependent 3-vectors)
    R, axis = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)), (0.0, 0.0, 1.0)
    p, com = (0.1, 0.2, 0.3), (0.0, 0.1, 0.2)
    inertia = ((0.3, 0.01, 0.02), (0.01, 0.2, 0.03), (0.02, 0.03, 0.1))
    theta = x(0.4) + 0.1                                      # q + offset
    r, c, s = ne_steps.joint_motion(prismatic, p, axis, theta)
    w, wr, wd, a = ne_steps.forward_step(prismatic, R, axis, r, c, s, x(0.5), x(0.6), x(0.7), plain,
                                         vec(), vec(), vec(), vec())
    u, f, mu = ne_steps.body_force(prismatic, axis, 2.0, com, inertia, plain, w, wr, wd, a, vec(), vec())
    drives.joint_force(u, x(0.5), x(0.6), 0.01, 0.02, 0.03, -0.03)
    f_p, mu_p = ne_steps.to_parent(prismatic, R, axis, c, s, r, f, mu)
    v3.add(vec(), f_p), v3.add(vec(), mu_p)
    return Counted.flops, Counted.compares, Counted.trig


def flops_per_state(robot) -> int:
    per_type = {True: counted_body(True)[0], False: counted_body(False)[0]}
    return sum(per_type[bool(p)] for p in robot.is_prismatic)


# -- peers ----------------------------------------------------------------------------

def pin_model(robot):
    import reference

    with reference.engine("pinocchio").load(robot, "canonical") as instance:
        return instance.model


def dgemm_rate(repeat: int, size: int = 2000) -> list:
    """GFLOP/s of numpy's matmul of two size x size float64 matrices, per repeat."""
    rng = np.random.default_rng(0)
    A, B = rng.standard_normal((size, size)), rng.standard_normal((size, size))
    A @ B
    return [2 * size ** 3 / timed(lambda: A @ B, 1) / 1e9 for _ in range(repeat)]


def dgemm_one_thread(repeat: int) -> list | None:
    """The same DGEMM with one BLAS thread (a fresh process: BLAS reads its thread count at load)."""
    code = (f"import sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import kernel; "
            f"print(*kernel.dgemm_rate({repeat}))")
    env = {**os.environ, **{k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}}
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600,
                             check=True).stdout
    except (subprocess.SubprocessError, OSError):
        return None
    return [float(x) for x in out.split()]


def former_kernel(revision: str):
    """The newton_euler module of revision (and the modules it calls), from git, in a
    temporary package; None if git cannot show it."""
    names = ("newton_euler", "ne_steps", "vec3", "drives", "jit", "robot", "trig")   # trig: since issue 14

    def show_file(commit: str, name: str) -> str | None:
        shown = subprocess.run(["git", "show", f"{commit}:nedyn/{name}.py"], cwd=ROOT, capture_output=True, text=True)
        return shown.stdout if shown.returncode == 0 else None

    try:
        commit = subprocess.run(["git", "rev-parse", revision], cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.strip()
        sources = {name: show_file(commit, name) for name in names}
    except (subprocess.SubprocessError, OSError):
        return None, None
    sources = {name: text for name, text in sources.items() if text is not None}
    if "newton_euler" not in sources:
        return None, commit
    if sources["newton_euler"] == Path(newton_euler.__file__).read_text():
        return None, commit
    package = f"nedyn_former_{commit[:12]}"
    folder = Path(tempfile.gettempdir()) / "nedyn-benchmark" / package
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "__init__.py").write_text("")
    for name, text in sources.items():
        path = folder / f"{name}.py"
        if not path.exists() or path.read_text() != text:   # unchanged files keep numba's disk cache
            path.write_text(text)
    sys.path.insert(0, str(folder.parent))
    return importlib.import_module(f"{package}.newton_euler"), commit


# -- the figures ----------------------------------------------------------------------

def header() -> None:
    """The machine and the versions the figures are measured with."""
    import numba
    import pinocchio as pin

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores ({newton_euler.max_threads()} usable), "
          f"{platform.platform()}; load average {os.getloadavg()[0]:.2f}")
    print(f"versions: python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
          f"pinocchio {pin.__version__}; CHUNK {newton_euler.CHUNK}, PARALLEL_WORK {newton_euler.PARALLEL_WORK}")


def figures(repeat: int, scale: float, former_revision: str | None) -> None:
    """Print the kernel's figures: repeat repeats of each, calls scaled by scale (1 full,
    0.25 quick); the former kernel of former_revision too, unless None."""
    import pinocchio as pin

    print(f"each figure: best (spread of the median) of {repeat} repeats; ratio = peer / nedyn (above 1: nedyn "
          "faster), from the bests and from the medians\n")

    flops_r, compares_r, trig_r = counted_body(False)
    flops_p, compares_p, trig_p = counted_body(True)
    flops_rm = counted_body(False, plain=False)[0]
    flops_pm = counted_body(True, plain=False)[0]
    print(f"flops per body and state (counted: +, -, *, negation): revolute {flops_r} ({flops_rm} with qdr), "
          f"prismatic {flops_p} ({flops_pm} with qdr); plus {compares_r} comparisons (Coulomb friction) "
          f"and, revolute, {trig_r // 2} sincos\n")

    batch = 10_000
    rng = np.random.default_rng(0)
    rates = {}
    print(f"  {'figure':<44} {'nedyn':>10}        {'peer':<34} {'peer':>10}          {'ratio':>6} {'median':>6}")
    for name in ("ur5", "talos_reduced"):
        robot = nedyn.load(name).rigid_body()
        model = pin_model(robot)
        pool = pin.ModelPool(model, 2)
        Q, QD, QDD = rng.uniform(-1, 1, (3, batch, robot.n))
        QT, QDT, QDDT = (np.asfortranarray(x.T) for x in (Q, QD, QDD))
        tau = np.zeros((model.nv, batch))
        number = max(1, int(5 * scale))
        ours, theirs, ours_1 = alternate([lambda: nedyn.ne(robot, Q, QD, QDD),
                                          lambda: pin.rneaInParallel(2, pool, QT, QDT, QDDT, tau),
                                          lambda: newton_euler.ne_alpha(robot, Q, QD, QDD, motor_inertia=True,
                                                                        friction=True, threads=1)],
                                         number, repeat)
        threads = newton_euler.thread_count(batch, robot.n)
        per_state = lambda times: [t / batch for t in times]      # noqa: E731
        show(f"ne, B = 10,000, per state ({name}, {robot.n} joints, {threads} threads)", per_state(ours),
             "pinocchio.rneaInParallel, 2 threads", per_state(theirs))
        flops = flops_per_state(robot) * batch
        rates[name] = ([flops / t / 1e9 for t in ours], [flops / t / 1e9 for t in ours_1], threads)
        rates[name + " ours"] = (ours, ours_1)

    dgemm = dgemm_rate(repeat)
    dgemm_1 = dgemm_one_thread(repeat)
    print(f"\n  DGEMM (numpy matmul, 2000 x 2000 float64): {max(dgemm):.1f} GFLOP/s best, "
          f"{statistics.median(dgemm):.1f} median, in-process BLAS threads"
          + (f"; one thread {max(dgemm_1):.1f} best, {statistics.median(dgemm_1):.1f} median" if dgemm_1 else ""))
    for name in ("ur5", "talos_reduced"):
        rate, rate_1, threads = rates[name]
        line = (f"  kernel GFLOP/s on {name}: {max(rate):.1f} best ({threads} threads) = {max(rate) / max(dgemm):.0%} "
                f"of DGEMM; one thread {max(rate_1):.1f}")
        if dgemm_1:
            line += f" = {max(rate_1) / max(dgemm_1):.0%} of the one-thread DGEMM"
        print(line)

    puma = nedyn.load("puma560")
    model = pin_model(puma.without_friction())
    data = model.createData()
    q, qd, qdd = np.array(puma.poses["qn"]), np.full(puma.n, 0.3), np.full(puma.n, 0.2)
    number = max(100, int(20_000 * scale))
    print()
    for label, args_ in (("(n,)", (q, qd, qdd)), ("(1, n)", (q[None], qd[None], qdd[None]))):
        ours, theirs = alternate([lambda: nedyn.ne(puma, *args_), lambda: pin.rnea(model, data, q, qd, qdd)],
                                 number, repeat)
        show(f"ne, one state {label} (puma560)", ours, "pinocchio.rnea", theirs)

    if former_revision is None:
        return
    former, commit = former_kernel(former_revision)
    print()
    if former is None:
        print(f"  former kernel: revision {former_revision} ({commit or 'no git'}) has this tree's newton_euler.py "
              "or cannot be shown; give --former REV")
        return
    former_threads = ({"threads": 1} if "threads" in inspect.signature(former.ne_alpha).parameters else {})
    print(f"  former kernel: newton_euler.py of {commit[:10]} (nedyn/ modules from git), against this tree")
    for name in ("ur5", "talos_reduced"):
        robot = nedyn.load(name).rigid_body()
        Q, QD, QDD = rng.uniform(-1, 1, (3, batch, robot.n))
        number = max(1, int(5 * scale))
        old, new_1, new = alternate([lambda: former.ne_alpha(robot, Q, QD, QDD, motor_inertia=True, friction=True,
                                                                **former_threads),
                                     lambda: newton_euler.ne_alpha(robot, Q, QD, QDD, motor_inertia=True,
                                                                   friction=True, threads=1),
                                     lambda: newton_euler.ne_alpha(robot, Q, QD, QDD, motor_inertia=True,
                                                                   friction=True)], number, repeat)
        per_state = lambda times: [t / batch for t in times]      # noqa: E731
        show(f"kernel, one thread, B = 10,000 ({name})", per_state(new_1), "former kernel (one thread)",
             per_state(old))
        show(f"kernel, {newton_euler.thread_count(batch, robot.n)} threads, B = 10,000 ({name})", per_state(new),
             "former kernel (one thread)", per_state(old))
    n = puma.n
    ours, theirs = alternate([lambda: nedyn.ne(puma, q, qd, qdd),
                              lambda: former.ne_alpha(puma, q.reshape(1, n), qd.reshape(1, n), qdd.reshape(1, n),
                                                      motor_inertia=True, friction=True)[0]],
                             max(100, int(20_000 * scale)), repeat)
    show("ne, one state (n,) (puma560)", ours, "former: ne_alpha of (1, n) reshapes", theirs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and calls")
    parser.add_argument("--repeat", type=int, default=None, help="repeats of each figure (default 9, quick 3)")
    parser.add_argument("--former", default="HEAD", help="the revision whose kernel is the former one (default HEAD)")
    args = parser.parse_args()
    header()
    figures(args.repeat or (3 if args.quick else 9), 0.25 if args.quick else 1.0, args.former)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
