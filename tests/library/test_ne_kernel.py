"""The compiled NE kernel near the hardware (nedyn/newton_euler.py): chunks of states laid
out struct-of-arrays, one vectorised loop per joint type and variant, threads over slices
of the batch, and the lean one-state path. Each gives the numbers of the numpy batch
driver, bit for bit: serial or threaded, revolute-only or with prismatic joints, chains
or trees, whatever the batch size and wherever a state sits in its batch."""

import contextlib
import dataclasses
import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import nedyn
from nedyn import jit, newton_euler, states
from strategies import dh_joints, dh_tables, random_states, seeds
from urdf_trees import to_urdf, trees

pytestmark = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed (pip install 'nedyn[fast]')")

CHUNK = newton_euler.CHUNK
# batch sizes about the chunk: a partial chunk (the scalar remainder of each loop), one chunk,
# a chunk and a state, several chunks
BATCHES = [1, 3, CHUNK - 1, CHUNK, CHUNK + 1, 2 * CHUNK + 5]
SWITCHES = [dict(), dict(gravity=False), dict(motor_inertia=True, friction=True)]


def batch_driver(robot, q, qd, qdd, qdr=None, gravity=True, wrench=None, motor_inertia=False, friction=False,
                 wrench_frame=None):
    """ne_alpha through the numpy batch driver."""
    body, T = robot.frames[wrench_frame or robot.ee_frame] if wrench is not None else (-1, np.eye(4))
    if body < 0:
        body, wrench = -1, None
    return newton_euler._over_batch(newton_euler.constants(robot), newton_euler._drive(robot, motor_inertia, friction),
                                    q, qd, qdd, qdr, gravity, body, T,
                                    newton_euler._NO_WRENCH if wrench is None else wrench)


@contextlib.contextmanager
def parallel_work(body_states: int):
    """Threads from body_states body-states per thread on (PARALLEL_WORK = 1: from two chunks)."""
    saved = newton_euler.PARALLEL_WORK
    newton_euler.PARALLEL_WORK = body_states
    try:
        yield
    finally:
        newton_euler.PARALLEL_WORK = saved


@contextlib.contextmanager
def recorded_slices():
    """Record (start, stop, thread) of each call of the compiled kernel."""
    calls, kernel = [], newton_euler._kernel

    def recording(*args):
        calls.append((args[-2], args[-1], threading.get_ident()))
        return kernel(*args)

    newton_euler._kernel = recording
    try:
        yield calls
    finally:
        newton_euler._kernel = kernel


def same_numbers(robot, seed, batch, threads=(1, 2)):
    """ne_alpha, serial and threaded (threads from two chunks on), equals the batch driver on
    every switch and variant (plain, reference velocity, wrench)."""
    q, qd, qdd = random_states(robot.n, seed, batch=batch)
    rng = np.random.default_rng(seed)
    qdr, wrench = rng.uniform(-2, 2, q.shape), rng.uniform(-5, 5, (batch, 6))
    with parallel_work(1):
        for switches in SWITCHES:
            for extra in (dict(), dict(qdr=qdr), dict(wrench=wrench)):
                expected = batch_driver(robot, q, qd, qdd, **switches, **extra)
                for count in threads:
                    got = newton_euler.ne_alpha(robot, q, qd, qdd, threads=count, **switches, **extra)
                    assert np.array_equal(got, expected), (batch, count, switches, list(extra))


@st.composite
def revolute_tables(draw):
    """A random DH robot with revolute joints only (the kernel's revolute loops alone)."""
    table = draw(dh_tables())
    return dataclasses.replace(table, joints=tuple(draw(dh_joints("revolute")) for _ in table.joints))


@st.composite
def mixed_tables(draw):
    """A random DH robot with at least one prismatic joint among revolute ones."""
    table = draw(dh_tables())
    joints = list(table.joints)
    k = draw(st.integers(0, len(joints) - 1))
    joints[k] = draw(dh_joints("prismatic"))
    return dataclasses.replace(table, joints=tuple(joints))


def tree_robot(tmp_path_factory, tree):
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    return nedyn.load(path)


@given(table=revolute_tables(), seed=seeds, batch=st.sampled_from(BATCHES))
def test_kernel_equals_batch_driver_on_revolute_chains(table, seed, batch):
    robot = nedyn.robot_from_dh(table)
    assert not robot.is_prismatic.any()
    same_numbers(robot, seed, batch)


@given(table=mixed_tables(), seed=seeds, batch=st.sampled_from(BATCHES))
def test_kernel_equals_batch_driver_on_chains_with_prismatic_joints(table, seed, batch):
    robot = nedyn.robot_from_dh(table)
    assert robot.is_prismatic.any()
    same_numbers(robot, seed, batch)


@given(tree=trees(), seed=seeds, batch=st.sampled_from(BATCHES))
def test_kernel_equals_batch_driver_on_trees(tmp_path_factory, tree, seed, batch):
    same_numbers(tree_robot(tmp_path_factory, tree), seed, batch)


@pytest.mark.parametrize("name", ["ur5", "stanford", "talos_reduced"])
def test_kernel_equals_batch_driver_around_the_thread_threshold(name):
    """At the real threshold: one thread below 2 PARALLEL_WORK body-states, two from there
    (when two may run); the same numbers on both sides and with any thread count."""
    robot = nedyn.load(name)
    edge = -(-2 * newton_euler.PARALLEL_WORK // robot.n)
    assert newton_euler.thread_count(edge - 1, robot.n, 2) == 1 and newton_euler.thread_count(edge, robot.n, 2) == 2
    for batch in (edge - 1, edge, edge + CHUNK + 1):
        q, qd, qdd = random_states(robot.n, batch, batch=batch)
        expected = batch_driver(robot, q, qd, qdd, motor_inertia=True, friction=True)
        for count in (1, 2, 3):
            with recorded_slices() as calls:
                got = newton_euler.ne_alpha(robot, q, qd, qdd, motor_inertia=True, friction=True, threads=count)
            assert np.array_equal(got, expected), (batch, count)
            assert len(calls) == newton_euler.thread_count(batch, robot.n, count)
            cuts = sorted((a, b) for a, b, _ in calls)      # contiguous slices, at multiples of CHUNK
            assert cuts[0][0] == 0 and cuts[-1][1] == batch
            assert all(b == a2 and b % CHUNK == 0 for (_, b), (a2, _) in zip(cuts, cuts[1:]))


def test_a_state_gives_the_same_numbers_wherever_it_sits_in_a_batch():
    """A state in a vectorised lane, in the scalar remainder, in the second thread's slice or
    alone (the one-state kernel): the same numbers."""
    robot = nedyn.load("stanford")      # revolute and prismatic joints
    q, qd, qdd = random_states(robot.n, 5, batch=2 * CHUNK + 3)
    with parallel_work(1):
        whole = newton_euler.ne_alpha(robot, q, qd, qdd, threads=2, motor_inertia=True, friction=True)
    for k in (0, 1, CHUNK - 1, CHUNK, 2 * CHUNK, 2 * CHUNK + 2):
        alone = newton_euler.ne_alpha(robot, q[k:k + 1], qd[k:k + 1], qdd[k:k + 1], motor_inertia=True, friction=True)
        assert np.array_equal(alone[0], whole[k]), k
        assert np.array_equal(nedyn.ne(robot, q[k], qd[k], qdd[k]), whole[k]), k


@given(table=mixed_tables(), seed=seeds)
def test_one_state_path_equals_the_batch_path_on_chains(table, seed):
    check_one_state(nedyn.robot_from_dh(table), seed)


@given(tree=trees(), seed=seeds)
def test_one_state_path_equals_the_batch_path_on_trees(tmp_path_factory, tree, seed):
    check_one_state(tree_robot(tmp_path_factory, tree), seed)


def check_one_state(robot, seed):
    """(n,) and (1, n) states through nedyn.ne and ne_alpha: the numbers of the batch path."""
    q, qd, qdd = random_states(robot.n, seed, batch=1)
    for gravity in (True, False):
        expected = batch_driver(robot, q, qd, qdd, gravity=gravity, motor_inertia=True, friction=True)
        flat = nedyn.ne(robot, q[0], qd[0], qdd[0], gravity=gravity)
        assert flat.shape == (robot.n,) and np.array_equal(flat, expected[0])
        row = nedyn.ne(robot, q, qd, qdd, gravity=gravity)
        assert row.shape == (1, robot.n) and np.array_equal(row, expected)
        for switches in (dict(), dict(motor_inertia=True), dict(friction=True)):
            expected = batch_driver(robot, q, qd, qdd, gravity=gravity, **switches)
            assert np.array_equal(newton_euler.ne_alpha(robot, q[0], qd[0], qdd[0], gravity=gravity, **switches),
                                  expected[0])
            assert np.array_equal(newton_euler.ne_alpha(robot, q, qd, qdd, gravity=gravity, **switches), expected)


def refuse(*args, **kwargs):
    raise AssertionError("the one-state path broadcast or took a batch driver")


def test_one_state_path_takes_neither_broadcasting_nor_a_batch_driver(monkeypatch):
    robot = nedyn.load("puma560")
    q, qd, qdd = random_states(robot.n, 2, batch=1)
    expected = {shape: nedyn.ne(robot, *(x.reshape(shape) for x in (q, qd, qdd))) for shape in ((6,), (1, 6))}
    calls, kernel = [], newton_euler._one_state

    def recording(*args):
        calls.append(len(args))
        return kernel(*args)

    for name in ("broadcast_arrays", "broadcast", "as_vectors"):
        monkeypatch.setattr(states, name, refuse)
    monkeypatch.setattr(newton_euler, "_over_chunks", refuse)
    monkeypatch.setattr(newton_euler, "_over_batch", refuse)
    monkeypatch.setattr(newton_euler, "_one_state", recording)
    for shape, u in expected.items():
        assert np.array_equal(nedyn.ne(robot, *(x.reshape(shape) for x in (q, qd, qdd))), u)
    assert calls == [5, 5]          # five arguments: the pack, q, qd, qdd, out


def test_other_one_state_calls_take_the_general_path():
    """A wrench, a reference velocity, float32 or complex states, mixed or broadcast shapes:
    not the one-state kernel, and the same numbers as the batch of that state."""
    robot = nedyn.load("stanford")
    q, qd, qdd = random_states(robot.n, 4, batch=1)
    assert newton_euler.one_state(robot, q[0].astype(np.float32), qd[0], qdd[0]) is None
    assert newton_euler.one_state(robot, q[0], qd, qdd[0]) is None
    assert newton_euler.one_state(robot, q[0, :3], qd[0, :3], qdd[0, :3]) is None
    assert newton_euler.one_state(robot, np.float64(1.0), np.float64(1.0), np.float64(1.0)) is None
    full = dict(motor_inertia=True, friction=True)
    wrench = np.arange(6.0)
    assert np.array_equal(nedyn.ne(robot, q[0], qd[0], qdd[0], wrench=wrench),
                          batch_driver(robot, q, qd, qdd, wrench=wrench[None], **full)[0])
    assert np.array_equal(nedyn.ne(robot, q[0], qd, qdd[0]), batch_driver(robot, q, qd, qdd, **full))
    u = nedyn.ne(robot, q[0] + 1e-30j, qd[0], qdd[0])
    assert u.dtype == np.complex128 and np.array_equal(u.real, nedyn.ne(robot, q[0], qd[0], qdd[0]))
    assert np.array_equal(newton_euler.ne_alpha(robot, q[0], qd[0], qdd[0]), batch_driver(robot, q, qd, qdd)[0])


def test_thread_count_honours_the_limit(monkeypatch):
    robot = nedyn.load("ur5")
    batch = 40 * CHUNK
    q, qd, qdd = random_states(robot.n, 1, batch=batch)
    expected = batch_driver(robot, q, qd, qdd)

    def slices(**kwargs):
        """The number of slices the kernel ran, each in its own thread at the same time."""
        with recorded_slices() as calls:
            u = newton_euler.ne_alpha(robot, q, qd, qdd, **kwargs)
        assert np.array_equal(u, expected)
        assert len({thread for *_, thread in calls}) == min(len(calls), 2) or len(calls) > 2
        return len(calls)

    with parallel_work(1):
        monkeypatch.setenv(newton_euler.THREADS_VARIABLE, "1")
        assert newton_euler.max_threads() == 1 and slices() == 1
        assert slices(threads=3) == 3           # the argument wins over the variable
        monkeypatch.setenv(newton_euler.THREADS_VARIABLE, "3")
        assert newton_euler.max_threads() == 3 and slices() == 3
        assert slices(threads=1) == 1 and slices(threads=2) == 2
        monkeypatch.delenv(newton_euler.THREADS_VARIABLE)
        assert newton_euler.max_threads() == len(os.sched_getaffinity(0))
        for bad in ("0", "-2", "two", "1.5"):
            monkeypatch.setenv(newton_euler.THREADS_VARIABLE, bad)
            with pytest.raises(ValueError, match=newton_euler.THREADS_VARIABLE):
                newton_euler.ne_alpha(robot, q, qd, qdd)
        monkeypatch.delenv(newton_euler.THREADS_VARIABLE)
        for bad in (0, -1, 1.5):
            with pytest.raises(ValueError, match="threads"):
                newton_euler.ne_alpha(robot, q, qd, qdd, threads=bad)
    # below the threshold one thread, whatever the limit
    assert newton_euler.thread_count(2 * newton_euler.PARALLEL_WORK // robot.n - 1, robot.n, 8) == 1


def test_the_kernels_run_without_the_gil():
    """Two Python threads each calling ne_alpha on a large batch overlap in the kernel (nogil),
    and still give the serial numbers."""
    robot = nedyn.load("talos_reduced")
    q, qd, qdd = random_states(robot.n, 3, batch=600)
    expected = newton_euler.ne_alpha(robot, q, qd, qdd, threads=1)
    results = [None, None]

    def work(k):
        results[k] = newton_euler.ne_alpha(robot, q, qd, qdd, threads=1)

    workers = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert all(np.array_equal(r, expected) for r in results)
    assert newton_euler._kernel.targetoptions.get("nogil") and newton_euler._one_state.targetoptions.get("nogil")


def test_without_numba_the_numpy_driver_gives_the_same_numbers(monkeypatch):
    """With the compiled kernels switched off (as without numba), every path answers through
    the batch driver, with the same numbers."""
    robot = nedyn.load("stanford")
    q, qd, qdd = random_states(robot.n, 6, batch=CHUNK + 3)
    def answers():
        return {"batch": newton_euler.ne_alpha(robot, q, qd, qdd, motor_inertia=True),
                "flat": nedyn.ne(robot, q[0], qd[0], qdd[0]), "row": nedyn.ne(robot, q[:1], qd[:1], qdd[:1]),
                "flat ne_alpha": newton_euler.ne_alpha(robot, q[0], qd[0], qdd[0], gravity=False),
                "momentum": nedyn.momentum(robot, q[:3], qd[:3])}

    compiled = answers()
    monkeypatch.setattr(newton_euler, "COMPILED", False)
    monkeypatch.setattr(newton_euler, "_kernel", refuse)
    monkeypatch.setattr(newton_euler, "_one_state", refuse)
    got = answers()
    for name, value in got.items():
        assert value.shape == compiled[name].shape and np.array_equal(value, compiled[name]), name


def run(code: str, **env) -> str:
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                            env={**os.environ, **env}, cwd=os.path.dirname(__file__))
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_nedyn_imports_and_answers_without_numba():
    """NEDYN_NUMBA=0 (as if numba were missing): no compiled code, the same numbers."""
    code = ("import numpy as np, nedyn\nfrom nedyn import jit\nr = nedyn.load('stanford')\n"
            "q = np.linspace(-1, 1, r.n)\nu = [nedyn.ne(r, q, q, q), nedyn.ne(r, q[None], q[None], q[None])[0],"
            " nedyn.ne(r, np.tile(q, (70, 1)), q, q)[69]]\nprint(jit.AVAILABLE, *(x.tobytes().hex() for x in u))")
    without = run(code, NEDYN_NUMBA="0").split()
    with_numba = run(code).split()
    assert without[0] == "False" and with_numba[0] == "True"
    assert len(set(without[1:] + with_numba[1:])) == 1


def test_the_disk_cache_stamp_covers_every_source_the_kernels_call_into():
    files = {os.path.basename(path) for path in newton_euler._kernel.py_func._nedyn_sources}
    assert files >= {"vec3.py", "drives.py", "ne_steps.py", "newton_euler.py", "jit.py"}
    assert set(newton_euler._one_state.py_func._nedyn_sources) == set(newton_euler._kernel.py_func._nedyn_sources)


def test_the_kernels_come_from_the_disk_cache_in_a_new_process():
    code = ("import numpy as np, nedyn\nfrom nedyn import newton_euler as ne\nr = nedyn.load('ur5')\n"
            "q = np.zeros((3, r.n))\nne.ne_alpha(r, q, q, q)\nnedyn.ne(r, q[0], q[0], q[0])\n"
            "print(sum(ne._kernel.stats.cache_hits.values()), sum(ne._kernel.stats.cache_misses.values()),"
            " sum(ne._one_state.stats.cache_hits.values()), sum(ne._one_state.stats.cache_misses.values()))")
    run(code)                                   # compiles and writes the cache if it is stale
    hits, misses, one_hits, one_misses = map(int, run(code).split())
    assert (hits, misses, one_hits, one_misses) == (1, 0, 1, 0)


def test_every_compiled_step_has_a_name_of_its_own():
    """numba names machine code by module, qualified name, a per-process counter and the
    argument types; two jitable functions of one name (closures of one factory) could be
    linked in place of each other when a kernel comes from the disk cache, written by a
    process that counted differently (numba issue 10486). It happened: the prismatic steps
    of newton_euler._specialise ran as revolute ones after some test orders."""
    import nedyn.composite, nedyn.kinematics  # noqa: F401  (every module with compiled steps)

    names = [(fn.__module__, fn.__qualname__) for fn in jit.JITABLE]
    assert len(names) == len(set(names)), sorted({n for n in names if names.count(n) > 1})
    specialised = {fn.__qualname__ for fn in jit.JITABLE if fn.__module__ == "nedyn.newton_euler"
                   and fn.__qualname__.startswith(("forward_", "backward_"))}
    assert specialised == {f"{step}_{joint}_{variant}" for step in ("forward", "backward")
                           for joint in ("revolute", "prismatic") for variant in ("plain", "reference")}
