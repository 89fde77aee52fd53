"""Floating bases: the root link a free body (Pinocchio's free flyer coordinates)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings

import findings
import nedyn
from nedyn import floating, newton_euler
from strategies import seeds
from tolerances import ROUNDING
from urdf_trees import to_urdf, trees

# legged, humanoid and flying robots of example-robot-data, and one arm
ROBOTS = ("solo", "talos_reduced", "a1", "anymal_b_simple_anymal", "bolt", "borinot_flying_arm_2", "ur5")
BUDGET = 1e-12          # scaled error against Pinocchio (same algorithms, double precision)


def random_states(robot, batch: int, seed: int = 0):
    """q (random position and uniformly random orientation), v, a over a batch."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.5, 1.5, (batch, robot.nq))
    quaternion = rng.normal(size=(batch, 4))
    q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    v, a = rng.normal(size=(2, batch, robot.nv)) * 2.0
    return q, v, a


def scaled(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, float(np.abs(b).max())))


@pytest.fixture(scope="module", params=ROBOTS)
def floating_robot(request):
    return nedyn.load(request.param, base="floating").rigid_body()


def test_coordinates():
    fixed, free = nedyn.load("solo"), nedyn.load("solo", base="floating")
    assert (free.nq, free.nv, free.n) == (fixed.n + 7, fixed.n + 6, fixed.n)
    assert free.floating and not fixed.floating and "floating base" in repr(free)
    assert free.root_mass > 0 and fixed.root_mass == free.root_mass      # read in both, acting in one
    with pytest.raises(ValueError, match="base must be one of 'fixed', 'floating', got 'free'"):
        nedyn.load("solo", base="free")
    with pytest.raises(ValueError, match="floating base"):
        free.with_base(np.eye(4))


@pytest.mark.parametrize("mode", ["native", "canonical"])
def test_every_term_agrees_with_pinocchios_free_flyer(floating_robot, mode):
    import reference

    robot = floating_robot
    q, v, a = random_states(robot, 4)
    u_in = 10.0 * np.random.default_rng(9).normal(size=(4, robot.nv))
    with reference.engine("pinocchio").load(robot, mode) as pin:
        expected = {
            "u": np.array([pin._inverse_dynamics(*s) for s in zip(q, v, a)]),
            "g": np.array([pin._gravity(s) for s in q]),
            "M": np.array([pin._mass_matrix(s) for s in q]),
            "c": np.array([pin._bias(*s) - pin._gravity(s[0]) for s in zip(q, v)]),
            "p": np.array([pin._mass_matrix(s) @ x for s, x in zip(q, v)]),
            "C": np.array([pin._coriolis_matrix(*s) for s in zip(q, v)]),
            "qdd": np.array([pin._forward_dynamics(*s) for s in zip(q, v, u_in)]),
        }
    got = {"u": nedyn.ne(robot, q, v, a), "g": nedyn.gravity(robot, q), "M": nedyn.inertia(robot, q),
           "c": nedyn.coriolis(robot, q, v), "p": nedyn.momentum(robot, q, v), "qdd": nedyn.accel(robot, q, v, u_in),
           "C": nedyn.coriolis_matrix(robot, q, v, method="christoffel")}
    errors = {k: scaled(got[k], expected[k]) for k in expected}
    assert max(errors.values()) < BUDGET, errors
    assert got["u"].shape == (4, robot.nv) and got["M"].shape == (4, robot.nv, robot.nv)


def test_both_drivers_give_the_same_bits(floating_robot):
    robot = floating_robot
    q, v, a = random_states(robot, 70, seed=3)             # more than a chunk of the compiled kernel
    u = newton_euler.ne_alpha(robot, q, v, a, motor_inertia=True, friction=True)
    u_batch = newton_euler.ne_alpha(robot, q.astype(complex), v, a, motor_inertia=True, friction=True)
    assert np.array_equal(u_batch.real, u) and not u_batch.imag.any()
    modified = newton_euler.ne_alpha(robot, q, v, a, qdr=v[::-1])
    assert np.array_equal(newton_euler.ne_alpha(robot, q.astype(complex), v, a, qdr=v[::-1]).real, modified)
    for term in (lambda x: nedyn.inertia(robot, x), lambda x: nedyn.coriolis_matrix(robot, x, v, method="christoffel")):
        assert np.array_equal(term(q.astype(complex)).real, term(q))
    # the LTL factor's square roots and divisions in complex arithmetic round differently from real ones:
    # the two accelerations agree to rounding in the backward sense (M is ill-conditioned on a floating arm)
    x, x_complex = nedyn.accel(robot, q, v, a), nedyn.accel(robot, q.astype(complex), v, a).real
    M = nedyn.inertia(robot, q)
    backward = np.abs(np.einsum("bij,bj->bi", M, x - x_complex)).max() / (np.abs(M).max() * np.abs(x).max())
    assert backward < 1e-14
    one = nedyn.ne(robot, q[5], v[5], a[5])
    assert one.shape == (robot.nv,) and np.array_equal(one, u[5])
    low_level = newton_euler.ne_alpha(robot, q[5], v[5], a[5], motor_inertia=True, friction=True)
    assert low_level.shape == (robot.nv,) and np.array_equal(low_level, u[5])


def check_base_block(robot, q):
    """M[:6, :6] = the composite rigid body about the root origin, root frame, from the
    body poses (root at the identity): [[m 1, -m [c]x], [m [c]x, I_c - m [c]x^2]]."""
    q = q.copy()
    q[:7] = (0, 0, 0, 0, 0, 0, 1)
    T = nedyn.body_poses(robot, q)
    masses = np.concatenate([[robot.root_mass], robot.mass])
    coms = np.vstack([robot.root_com, np.einsum("nij,nj->ni", T[:, :3, :3], robot.com) + T[:, :3, 3]])
    inertias = np.concatenate([[robot.root_inertia_com],
                               np.einsum("nij,njk,nlk->nil", T[:, :3, :3], robot.inertia_com, T[:, :3, :3])])
    m = masses.sum()
    c = (masses[:, None] * coms).sum(0) / m if m > 0 else np.zeros(3)

    def hat(x):
        return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])

    I_c = sum(I - mk * hat(ck - c) @ hat(ck - c) for mk, ck, I in zip(masses, coms, inertias))
    expected = np.block([[m * np.eye(3), -m * hat(c)], [m * hat(c), I_c - m * hat(c) @ hat(c)]])
    assert scaled(nedyn.inertia(robot, q)[:6, :6], expected) < 1e-13


def check_locked_joints_move_as_one_body(robot, q, v, a):
    """With the joints locked (no joint velocity or acceleration) the robot is one rigid
    body: the root's wrench is that body's Newton-Euler equation in the root frame,
    I (a - (R^T g, 0)) + v x* (I v), I = M[:6, :6] (its spatial inertia about the root
    origin), v x* = [[w x, 0], [v x, w x]] for (linear, angular) coordinates. M symmetric,
    positive semi-definite (definite with every body massive)."""
    v, a = v.copy(), a.copy()
    v[:, 6:] = a[:, 6:] = 0.0
    M = nedyn.inertia(robot, q)
    assert np.array_equal(M, M.transpose(0, 2, 1))
    smallest = np.linalg.eigvalsh(M)[:, 0].min()
    assert smallest >= -1e-12 * np.abs(M).max()
    inertias = np.concatenate([[robot.root_inertia_com], robot.inertia_com])
    if min(robot.root_mass, robot.mass.min(initial=np.inf)) > 0 and np.linalg.eigvalsh(inertias).min() > 0:
        assert smallest > 0             # every body's spatial inertia definite: M is
    I = M[:, :6, :6]
    R = floating.rotation(q[:, 3:7])
    gravity = np.concatenate([np.einsum("bji,j->bi", R, robot.gravity), np.zeros((len(q), 3))], axis=1)
    h = np.einsum("bij,bj->bi", I, v[:, :6])
    w, lin = v[:, 3:6], v[:, :3]
    cross_force = np.concatenate([np.cross(w, h[:, :3]), np.cross(lin, h[:, :3]) + np.cross(w, h[:, 3:])], axis=1)
    expected = np.einsum("bij,bj->bi", I, a[:, :6] - gravity) + cross_force
    u = nedyn.ne(robot.rigid_body(), q, v, a)
    assert scaled(u[:, :6], expected) < 1e-12


def test_a_robot_with_locked_joints_moves_as_one_rigid_body(floating_robot):
    check_locked_joints_move_as_one_body(floating_robot, *random_states(floating_robot, 3, seed=18))


def check_gravity_gradient(robot, q):
    """g = the gradient of the potential energy along the coordinates of v (through integrate)."""
    h = 1e-6
    gradient = np.array([(nedyn.potential_energy(robot, floating.integrate(robot, q, h * e))
                          - nedyn.potential_energy(robot, floating.integrate(robot, q, -h * e))) / (2 * h)
                         for e in np.eye(robot.nv)])
    assert scaled(nedyn.gravity(robot, q), gradient) < 1e-7


def check_linear_momentum(robot, q, v):
    """d/dt (R h) = m g for the linear momentum h = (M v)[:3] (root frame), when u = 0:
    hdot + w x h = m R^T g, with hdot = (Mdot v + M vdot)[:3]."""
    M = nedyn.inertia(robot, q)
    if np.linalg.eigvalsh(M)[:, 0].min() <= 1e-9 * max(1.0, np.abs(M).max()):
        return                                          # M singular: no forward dynamics
    vdot = nedyn.accel(robot, q, v, np.zeros_like(v))
    Mdot = nedyn.inertia_derivative(robot, q, v)
    h = np.einsum("bij,bj->bi", M, v)[:, :3]
    hdot = (np.einsum("bij,bj->bi", Mdot, v) + np.einsum("bij,bj->bi", M, vdot))[:, :3]
    R = floating.rotation(q[:, 3:7])
    mass = robot.root_mass + robot.mass.sum()
    expected = mass * np.einsum("bji,j->bi", R, robot.gravity)
    assert scaled(hdot + np.cross(v[:, 3:6], h), expected) < 1e-9


def check_factorisation(robot, q, v):
    """The Christoffel C and De Luca and Ferrajoli's S: C v = S v = c, Mdot - 2C and
    Mdot - 2S skew (Mdot along the joints: M does not depend on the root's pose); the
    modified NE is M qdd + S qdr + g; and the CRBA's M is the NE columns'."""
    c, Mdot = nedyn.coriolis(robot, q, v), nedyn.inertia_derivative(robot, q, v)
    for method in ("christoffel", "modified"):
        C = nedyn.coriolis_matrix(robot, q, v, method=method)
        assert scaled(np.einsum("bij,bj->bi", C, v), c) < 1e-12, method
        N = Mdot - 2 * C
        assert scaled(N + N.transpose(0, 2, 1), np.zeros_like(N)) < 1e-12 * max(1.0, float(np.abs(C).max())), method
    rng = np.random.default_rng(17)
    vr, a = rng.normal(size=(2,) + v.shape)
    M = nedyn.inertia(robot, q)
    expected = np.einsum("bij,bj->bi", M, a) + np.einsum("bij,bj->bi", C, vr) + nedyn.gravity(robot, q)
    assert scaled(nedyn.ne_modified(robot, q, v, vr, a), expected) < 1e-12
    assert scaled(M, nedyn.inertia(robot, q, method="ne")) < 1e-13


def check_batch_equals_loop(robot, q, v, a):
    """Each state of a batch gives the numbers it gives alone, (nq,) and (1, nq) alike."""
    batch = {"u": nedyn.ne(robot, q, v, a), "M": nedyn.inertia(robot, q), "g": nedyn.gravity(robot, q),
             "C": nedyn.coriolis_matrix(robot, q, v, method="christoffel"), "p": nedyn.momentum(robot, q, v)}
    for k in range(len(q)):
        alone = {"u": nedyn.ne(robot, q[k], v[k], a[k]), "M": nedyn.inertia(robot, q[k]),
                 "g": nedyn.gravity(robot, q[k]), "C": nedyn.coriolis_matrix(robot, q[k], v[k], method="christoffel"),
                 "p": nedyn.momentum(robot, q[k], v[k])}
        for key, value in alone.items():
            assert value.shape == batch[key].shape[1:], key
            assert np.array_equal(value, batch[key][k]), key
        assert np.array_equal(nedyn.ne(robot, q[k:k + 1], v[k:k + 1], a[k:k + 1])[0], batch["u"][k])


def test_the_christoffel_matrix_factorises_c_and_mdot(floating_robot):
    check_factorisation(floating_robot, *random_states(floating_robot, 3, seed=14)[:2])


def test_the_base_block_is_the_whole_robots_spatial_inertia(floating_robot):
    check_base_block(floating_robot, random_states(floating_robot, 1, seed=4)[0][0])


def test_gravity_is_the_gradient_of_the_potential_energy(floating_robot):
    check_gravity_gradient(floating_robot, random_states(floating_robot, 1, seed=5)[0][0])


def test_without_external_forces_only_gravity_changes_the_linear_momentum(floating_robot):
    check_linear_momentum(floating_robot, *random_states(floating_robot, 3, seed=6)[:2])


@given(tree=trees(), seed=seeds)
def test_random_floating_trees(tmp_path_factory, tree, seed):
    """Random URDF trees with a free root: Pinocchio's free flyer reading the same text, the
    Euler-Lagrange witness in its chart of the base (u, c from the energy method, and its
    mapped Christoffel C), the two drivers, and the identities above."""
    import reference

    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    robot = nedyn.load(path, base="floating").rigid_body()
    q, v, a = random_states(robot, 3, seed=seed)
    with reference.engine("pinocchio").load(robot, "native") as pin:
        for key, ours, theirs in (
                ("u", nedyn.ne(robot, q, v, a), [pin._inverse_dynamics(*x) for x in zip(q, v, a)]),
                ("M", nedyn.inertia(robot, q), [pin._mass_matrix(x) for x in q]),
                ("g", nedyn.gravity(robot, q), [pin._gravity(x) for x in q]),
                ("C", nedyn.coriolis_matrix(robot, q, v, method="christoffel"),
                 [pin._coriolis_matrix(*x) for x in zip(q, v)])):
            error = scaled(ours, np.array(theirs))
            findings.record_worst("nedyn vs Pinocchio's free flyer on random trees", key, error, f"n={robot.n}")
            assert error < ROUNDING, key
    with reference.engine("lagrange").load(robot, "canonical") as energy:      # Euler-Lagrange, in a chart
        for key, ours, theirs in (
                ("u", nedyn.ne(robot, q, v, a), [energy._inverse_dynamics(*x) for x in zip(q, v, a)]),
                ("c", nedyn.coriolis(robot, q, v), [energy._coriolis(*x) for x in zip(q, v)]),
                ("C", nedyn.coriolis_matrix(robot, q, v, method="christoffel"),
                 [energy._coriolis_matrix(*x) for x in zip(q, v)])):
            error = scaled(ours, np.array(theirs))
            findings.record_worst("nedyn vs the Euler-Lagrange witness on random floating trees", key, error,
                                  f"n={robot.n}")
            assert error < ROUNDING, key
    assert np.array_equal(newton_euler.ne_alpha(robot, q.astype(complex), v, a).real,
                          newton_euler.ne_alpha(robot, q, v, a))
    check_base_block(robot, q[0])
    check_batch_equals_loop(robot, q, v, a)
    check_locked_joints_move_as_one_body(robot, q, v, a)
    check_factorisation(robot, q, v)
    check_gravity_gradient(robot, q[0])
    check_linear_momentum(robot, q, v)


def test_a_wrench_on_the_root_link_is_its_generalised_force():
    robot = nedyn.load("solo", base="floating")
    q, v, a = random_states(robot, 2, seed=7)
    w = np.random.default_rng(8).normal(size=(2, 6))
    du = nedyn.ne(robot, q, v, a, wrench=w, wrench_frame=robot.base_link) - nedyn.ne(robot, q, v, a)
    assert scaled(du[:, :6], w) < 1e-14 and np.abs(du[:, 6:]).max() < 1e-12


def test_integrate_and_difference_are_pinocchios():
    import reference

    robot = nedyn.load("talos_reduced", base="floating")
    q, v, _ = random_states(robot, 6, seed=10)
    q1 = floating.integrate(robot, q, v, 0.7)
    assert np.abs(np.linalg.norm(q1[:, 3:7], axis=1) - 1).max() < 1e-15
    with reference.engine("pinocchio").load(robot, "native") as pin:
        import pinocchio

        expected = np.array([pinocchio.integrate(pin.model, a, 0.7 * b) for a, b in zip(q, v)])
        d = np.array([pinocchio.difference(pin.model, a, b) for a, b in zip(q, q1)])
    assert np.abs(q1[:, :3] - expected[:, :3]).max() < 1e-13 and np.abs(q1[:, 7:] - expected[:, 7:]).max() < 1e-13
    same_rotation = np.abs(floating.rotation(q1[:, 3:7]) - floating.rotation(expected[:, 3:7])).max()
    assert same_rotation < 1e-14
    assert np.abs(floating.difference(robot, q, q1) - d).max() < 1e-12
    assert np.abs(floating.difference(robot, q, q1) - 0.7 * v).max() < 1e-12
    assert np.abs(floating.integrate(robot, q, floating.difference(robot, q, q1)) - q1).max() < 1e-13


def test_small_rotations_take_the_series():
    robot = nedyn.load("solo", base="floating")
    q = np.zeros(robot.nq)
    q[6] = 1.0
    for angle in (0.0, 1e-9, 1e-5, 0.99e-4, 1.01e-4, 1e-3, 0.1, 3.0):
        v = np.zeros(robot.nv)
        v[:6] = (0.3, -0.2, 0.1, angle, 0.0, 0.0)
        assert np.abs(floating.difference(robot, q, floating.integrate(robot, q, v)) - v).max() < 1e-15, angle


@pytest.mark.parametrize("norm", [1 + 1e-6, 0.999, 0.0, np.nan])
def test_a_quaternion_that_is_not_unit_is_refused_never_normalised(norm):
    robot = nedyn.load("solo", base="floating")
    q, v, a = random_states(robot, 3, seed=11)
    q[1, 3:7] *= norm
    for call in (lambda: nedyn.ne(robot, q, v, a), lambda: nedyn.gravity(robot, q),
                 lambda: nedyn.inertia(robot, q), lambda: nedyn.body_poses(robot, q),
                 lambda: floating.integrate(robot, q, v)):
        with pytest.raises(ValueError, match=r"q\[3:7\] of robot 'solo' \(the base orientation.* at state #1"):
            call()


def test_rounding_of_a_unit_quaternion_is_accepted():
    robot = nedyn.load("solo", base="floating")
    q, v, a = random_states(robot, 1, seed=12)
    q[0, 3:7] *= 1 + 1e-12
    assert np.isfinite(nedyn.ne(robot, q, v, a)).all()


def test_wrong_sizes_name_the_expected_shape():
    robot = nedyn.load("solo", base="floating")
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 15\)"):
        nedyn.ne(robot, np.zeros(robot.n), np.zeros(robot.nv), np.zeros(robot.nv))
    q = np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(robot.n)]
    with pytest.raises(ValueError, match=r"qd must have shape \(\.\.\., 14\)"):
        nedyn.coriolis(robot, q, np.zeros(robot.nq))


def test_kawasakis_polarisation_is_refused_with_the_reason():
    robot = nedyn.load("solo", base="floating")
    q, v, _ = random_states(robot, 1)
    with pytest.raises(ValueError, match="needs a fixed base: a floating base's velocity is a body twist"):
        nedyn.coriolis_matrix(robot, q, v, method="christoffel_ne")


@pytest.mark.parametrize("name", ["quadrotor_base", "iris_simple"])
def test_a_robot_without_joints_is_a_single_free_body(name):
    """Refused with its base fixed (nothing moves), loaded floating: its M is the body's
    spatial inertia, and its NE is the Newton-Euler equation of one rigid body."""
    import reference

    with pytest.raises(nedyn.ModelError, match="no movable joint .with a floating base it loads as a single free"):
        nedyn.load(name)
    robot = nedyn.load(name, base="floating")
    assert (robot.n, robot.nq, robot.nv) == (0, 7, 6) and "no joints, floating base" in repr(robot)
    q, v, a = random_states(robot, 3, seed=19)
    check_locked_joints_move_as_one_body(robot, q, v, a)
    with reference.engine("pinocchio").load(robot, "native") as pin:
        assert scaled(nedyn.ne(robot, q, v, a), pin.inverse_dynamics(q, v, a)) < BUDGET
    motion = nedyn.simulate(robot, q[0], v[0], np.zeros(6), np.linspace(0.0, 0.2, 21))
    assert np.abs(np.linalg.norm(motion.q[:, 3:7], axis=1) - 1).max() < 1e-15


def test_a_robot_without_joints_takes_the_same_compiled_kernels():
    """Its joint arrays are empty but typed as any robot's (is_prismatic bool, not float64):
    no kernel is compiled again for it, which in the harness cost every engine process
    loading a second version from numba's cache."""
    from nedyn import composite

    robot = nedyn.load("quadrotor_base", base="floating")
    assert robot.is_prismatic.dtype == bool and robot.is_prismatic.shape == (0,)
    if not composite.COMPILED:
        pytest.skip("numba is not installed: no compiled kernel")
    other = nedyn.load("solo", base="floating")
    for r in (other, robot):
        q, v, _ = random_states(r, 2)
        nedyn.inertia(r, q)
        nedyn.coriolis_matrix(r, q, v)
    compiled = composite._terms_over_states.signatures
    assert len({s[1] for s in compiled}) == 1, compiled          # the prismatic flags: one type


@pytest.mark.parametrize("name", ["solo", "talos_reduced"])
def test_simulate_conserves_energy_to_fourth_order_and_keeps_the_quaternion_unit(name):
    """Free motion under gravity: the energy error of RKMK4 falls 16-fold when the step
    halves (classical RK4 on q + v dt would not even keep the quaternion unit)."""
    robot = nedyn.load(name, base="floating").rigid_body()
    q0, v0, _ = random_states(robot, 1, seed=15)
    drift = []
    for steps in (40, 80):
        motion = nedyn.simulate(robot, q0[0], v0[0], np.zeros(robot.nv), np.linspace(0.0, 0.4, steps + 1))
        energy = nedyn.kinetic_energy(robot, motion.q, motion.qd) + nedyn.potential_energy(robot, motion.q)
        drift.append(np.abs(energy - energy[0]).max())
        assert np.abs(np.linalg.norm(motion.q[:, 3:7], axis=1) - 1).max() < 1e-15
        assert motion.q.shape == (steps + 1, robot.nq) and motion.qdd.shape == (steps + 1, robot.nv)
    assert 12 < drift[0] / drift[1] < 20, drift


@settings(max_examples=max(5, settings.default.max_examples // 20))      # each example: 140 RKMK4 steps
@given(tree=trees(), seed=seeds)
def test_simulating_random_floating_trees_conserves_energy_to_fourth_order(tmp_path_factory, tree, seed):
    """Free motion of a random floating tree under gravity (every link massive), 0.2 s in
    20, 40 and 80 steps: the energy error of RKMK4 falls about 16-fold in the last halving
    (measured 11 to 18 over random trees; order 3.2 to 4.8 accepted), and the quaternion
    stays unit to rounding."""
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    robot = nedyn.load(path, base="floating").rigid_body()
    assume(robot.mass.min(initial=1.0) > 0 and robot.root_mass > 0)
    q0, v0, _ = random_states(robot, 1, seed=seed)
    drift = []
    for steps in (20, 40, 80):
        motion = nedyn.simulate(robot, q0[0], v0[0], np.zeros(robot.nv), np.linspace(0.0, 0.2, steps + 1))
        energy = nedyn.kinetic_energy(robot, motion.q, motion.qd) + nedyn.potential_energy(robot, motion.q)
        drift.append(np.abs(energy - energy[0]).max() / max(1.0, np.abs(energy).max()))
        assert np.abs(np.linalg.norm(motion.q[:, 3:7], axis=1) - 1).max() < 1e-14
    if drift[1] > 1e-11:            # well above rounding (about 1e-13 over 40 steps): the order shows
        assert 9 < drift[1] / drift[2] < 28, drift


def test_simulate_a_batch_of_floating_states_as_one_by_one():
    robot = nedyn.load("solo", base="floating").rigid_body()
    q0, v0, _ = random_states(robot, 2, seed=16)
    t = np.linspace(0.0, 0.05, 6)
    both = nedyn.simulate(robot, q0, v0, np.zeros(robot.nv), t)
    for k in range(2):
        one = nedyn.simulate(robot, q0[k], v0[k], np.zeros(robot.nv), t)
        assert np.abs(both.q[:, k] - one.q).max() < 1e-14 and np.abs(both.qd[:, k] - one.qd).max() < 1e-12


def test_fixed_base_results_are_unchanged_by_the_root_inertia():
    """The root link's inertia is read for every URDF but acts only on a floating base."""
    fixed = nedyn.load("solo")
    q, v, a = random_states(nedyn.load("solo", base="floating"), 4, seed=13)
    import dataclasses

    massless_root = dataclasses.replace(fixed, root_mass=0.0, root_com=np.zeros(3), root_inertia_com=np.zeros((3, 3)))
    assert np.array_equal(nedyn.ne(fixed, q[:, 7:], v[:, 6:], a[:, 6:]),
                          nedyn.ne(massless_root, q[:, 7:], v[:, 6:], a[:, 6:]))
