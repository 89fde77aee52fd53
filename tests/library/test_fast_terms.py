"""The composite-rigid-body terms (nedyn/composite.py) against the lecture's NE methods.

M by the CRBA (``nedyn.inertia``, default) against its columns NE_0(q, 0, e_i)
(``method="ne"``); the Christoffel C from composite inertias (``method="christoffel"``)
against Kawasaki's polarisation of the NE's c (``method="christoffel_ne"``); ``accel``
(CRBA, sparse LTL factorisation) against the NE equations of motion. On random DH
chains (standard and modified, prismatic joints, motor inertia), random URDF trees and
every model of the catalogue, for every input shape, real and complex.
"""

import numpy as np
import pytest
from hypothesis import given

import findings
import nedyn
from nedyn import composite, jit
from nedyn.catalogue import catalogue
from strategies import dh_tables, random_states, seeds
from tolerances import BATCH, ROUNDING, scaled_error
from urdf_trees import to_urdf, trees

# Two evaluations of M (or C) in double precision along different operation orders (the
# CRBA sums composite inertias about the joint origins, the NE forces body by body;
# Kawasaki's polarisation of c cancels |c(qd + e_i)| against |c(qd)| + |c(e_i)|). Seen
# with the thorough profile (2000 robots per property, two runs): M 1.5e-15 and C 2.1e-14
# on random chains and trees, M 6.4e-16 and C 2.3e-15 on the catalogue; 1e-13 is the
# budget the issue asks for.
FAST_VS_NE = 1e-13

# accel is judged by its backward error in the NE's equations of motion,
# |NE(q, qd, qdd) - u| / max(1, |u|, |M| |qdd|): rounding whatever the conditioning of M.
# Seen: 1.3e-14 (thorough runs). With inertias about the base origin (a first version) a 1-link
# arm 1 m out along its axis reached 1.3e-13: M_11 = 0.003 kg m^2 from 3 kg m^2 terms.
BACKWARD = 1e-13


def mv(M, x):
    return np.einsum("...ij,...j->...i", M, x)


def tree_robot(tmp_path_factory, tree):
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    return nedyn.load(path)


def make(kind, drawn, tmp_path_factory):
    return nedyn.robot_from_dh(drawn) if kind != "tree" else tree_robot(tmp_path_factory, drawn)


STRATEGIES = {"standard": dh_tables(), "modified": dh_tables(convention="modified"), "tree": trees()}
KINDS = list(STRATEGIES)


def backward_error(robot, q, qd, qdd, u) -> float:
    residual = np.abs(nedyn.ne(robot, q, qd, qdd) - u).max(axis=-1)
    M_norm = np.abs(nedyn.inertia(robot, q, method="ne")).sum(axis=-1).max(axis=-1)
    scale = np.maximum.reduce([np.ones(residual.shape), np.abs(u).max(axis=-1), M_norm * np.abs(qdd).max(axis=-1)])
    return float((residual / scale).max())


def check_terms(robot, q, qd, u, label):
    """M, C and accel of the fast paths against the NE methods, at states q, qd (B, n)."""
    M, M_ne = nedyn.inertia(robot, q), nedyn.inertia(robot, q, method="ne")
    error_M = scaled_error(M, M_ne)
    assert error_M < FAST_VS_NE, ("M", error_M)
    C = nedyn.coriolis_matrix(robot, q, qd, method="christoffel")
    C_ne = nedyn.coriolis_matrix(robot, q, qd, method="christoffel_ne")
    error_C = scaled_error(C, C_ne)
    assert error_C < FAST_VS_NE, ("C", error_C)
    findings.record_worst(f"fast vs NE, {label}", "mass_matrix", error_M, robot.name)
    findings.record_worst(f"fast vs NE, {label}", "coriolis_matrix", error_C, robot.name)
    smallest = np.linalg.eigvalsh(M_ne).min(axis=-1)
    defined = smallest > 1e-12 * np.maximum(1.0, np.abs(M_ne).max(axis=(-2, -1)))
    if defined.any():
        q, qd, u = q[defined], qd[defined], u[defined]
        error_accel = backward_error(robot, q, qd, nedyn.accel(robot, q, qd, u), u)
        assert error_accel < BACKWARD, ("accel", error_accel)
        findings.record_worst(f"fast vs NE, {label}", "forward_dynamics (backward error)", error_accel, robot.name)


@pytest.mark.parametrize("kind", KINDS)
def test_fast_terms_equal_the_ne_methods(kind, tmp_path_factory):
    @given(drawn=STRATEGIES[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, u = random_states(robot.n, seed, batch=5)
        check_terms(robot, q, qd, 20 * u, f"random {kind}")
    check()


@pytest.mark.parametrize("kind", KINDS)
def test_christoffel_factorises_c_and_mdot(kind, tmp_path_factory):
    """C qd = c; Mdot - 2C skew-symmetric; Mdot = C + C^T (Mdot exact, by complex step).

    Each residual is measured against the size of the terms it cancels, max(1, |C| |qd|)
    or max(1, |C|): on a planar arm Mdot is 0 while C is not (thorough profile: a residual
    of 1e-13 on |C| ~ 50, |Mdot| ~ 5e-14)."""
    @given(drawn=STRATEGIES[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, _ = random_states(robot.n, seed)
        C = nedyn.coriolis_matrix(robot, q, qd, method="christoffel")
        Mdot = nedyn.inertia_derivative(robot, q, qd)
        size = max(1.0, float(np.abs(C).max()), float(np.abs(Mdot).max()))
        residual = np.abs(mv(C, qd) - nedyn.coriolis(robot, q, qd)).max()
        assert residual <= FAST_VS_NE * size * max(1.0, float(np.abs(qd).sum(axis=-1).max()))
        K = Mdot - 2 * C
        assert np.abs(K + np.swapaxes(K, -1, -2)).max() <= FAST_VS_NE * size
        assert np.abs(C + np.swapaxes(C, -1, -2) - Mdot).max() <= FAST_VS_NE * size
    check()


@pytest.mark.parametrize("kind", KINDS)
def test_complex_states_give_the_ne_methods_complex_step_derivatives(kind, tmp_path_factory):
    """Complex q (complex-step derivatives) take the batch driver of the same algorithm:
    real and imaginary parts equal those of the NE methods on the same complex states."""
    @given(drawn=STRATEGIES[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, dq = random_states(robot.n, seed)
        h = 1e-30
        z = q + 1j * h * dq
        M, M_ne = nedyn.inertia(robot, z), nedyn.inertia(robot, z, method="ne")
        assert M.dtype == np.complex128
        assert scaled_error(M.real, M_ne.real) < FAST_VS_NE
        assert scaled_error(M.imag / h, M_ne.imag / h) < FAST_VS_NE
        C = nedyn.coriolis_matrix(robot, z, qd, method="christoffel")
        C_ne = nedyn.coriolis_matrix(robot, z, qd, method="christoffel_ne")
        assert scaled_error(C.real, C_ne.real) < FAST_VS_NE
        assert scaled_error(C.imag / h, C_ne.imag / h) < FAST_VS_NE
    check()


def test_accel_takes_complex_steps():
    """accel on complex states: the LTL factorisation and solves are analytic, so the
    complex step gives d qdd = -M^-1 (dM qdd + dn) along dq, with dM and dn the NE
    methods' own complex-step derivatives. (A central difference cannot check it: its
    cancellation error, eps cond(M) |qdd| / step, is 4e-3 here, cond(M) ~ 1e6.)"""
    robot = nedyn.load("stanford").rigid_body()      # a prismatic joint; no Coulomb kinks
    q, qd, dq = random_states(robot.n, 9, batch=3)
    u = 20 * np.random.default_rng(9).uniform(-1, 1, q.shape)
    h = nedyn.factorisation.COMPLEX_STEP
    z = q + 1j * h * dq
    qdd = nedyn.accel(robot, q, qd, u)
    complex_step = nedyn.accel(robot, z, qd, u).imag / h
    dM = nedyn.inertia(robot, z, method="ne").imag / h
    dn = nedyn.ne(robot, z, qd, np.zeros_like(qd)).imag / h
    M = nedyn.inertia(robot, q, method="ne")
    expected = np.linalg.solve(M, -(mv(dM, qdd) + dn)[..., None])[..., 0]
    assert scaled_error(complex_step, expected) < 1e-9       # cond(M) ~ 1e6 times rounding
    assert backward_error(robot, q, qd, nedyn.accel(robot, z, qd, u).real, u) < BACKWARD


@pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed (pip install 'nedyn[fast]')")
@pytest.mark.parametrize("kind", KINDS)
def test_compiled_driver_equals_batch_driver(kind, tmp_path_factory):
    """The compiled loop over states and the numpy batch run the same source: the same
    numbers, bit for bit (M, C and the LTL forward dynamics)."""
    @given(drawn=STRATEGIES[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, b = random_states(robot.n, seed, batch=6)
        c = composite.constants(robot)
        M, _ = composite._batch_terms(c, q, q, True, False)
        _, C = composite._batch_terms(c, q, qd, False, True)
        assert np.array_equal(composite.mass_matrix(robot, q), M)
        assert np.array_equal(composite.christoffel_matrix(robot, q, qd), C)
        x, failed = composite.solve_inertia(robot, q, b)
        with np.errstate(all="ignore"):
            L = M.transpose(1, 2, 0).copy()
            failed_batch = composite.factor(c.parent, L)
            x_batch = np.empty_like(x)
            composite.solve(c.parent, L, b.T.copy(), x_batch.T)
        assert np.array_equal(failed, np.broadcast_to(failed_batch, failed.shape))
        assert np.array_equal(x, x_batch, equal_nan=True)
    check()


def test_without_numba_the_batch_driver_gives_the_same_terms(monkeypatch):
    robot = nedyn.load("stanford")      # a prismatic joint
    q, qd, u = random_states(robot.n, 11, batch=4)
    expected = (nedyn.inertia(robot, q), nedyn.coriolis_matrix(robot, q, qd, method="christoffel"),
                nedyn.accel(robot, q, qd, u))
    monkeypatch.setattr(composite, "COMPILED", False)
    got = (nedyn.inertia(robot, q), nedyn.coriolis_matrix(robot, q, qd, method="christoffel"),
           nedyn.accel(robot, q, qd, u))
    for a, b in zip(got, expected):
        assert scaled_error(a, b) <= BATCH


SHAPES = [(), (1,), (5,), (2, 3)]


@pytest.mark.parametrize("lead", SHAPES, ids=lambda s: str(s + ("n",)))
@pytest.mark.parametrize("name", ["puma560", "stanford", "talos_reduced"])
def test_shapes_and_samples_one_by_one(name, lead):
    """(n,), (1, n), (B, n), (a, b, n): the shape of the input's leading axes, and each
    sample equal to the same sample alone, to the last bit."""
    robot = nedyn.load(name)
    rng = np.random.default_rng(len(lead))
    q, qd, u = (rng.uniform(-2, 2, lead + (robot.n,)) for _ in range(3))
    M = nedyn.inertia(robot, q)
    C = nedyn.coriolis_matrix(robot, q, qd, method="christoffel")
    qdd = nedyn.accel(robot, q, qd, u)
    assert M.shape == C.shape == lead + (robot.n, robot.n) and qdd.shape == lead + (robot.n,)
    flat = [x.reshape((-1,) + x.shape[len(lead):]) for x in (q, qd, u, M, C, qdd)]
    for k, (qk, qdk, uk, Mk, Ck, qddk) in enumerate(zip(*flat)):
        assert np.array_equal(Mk, nedyn.inertia(robot, qk)), k
        assert np.array_equal(Ck, nedyn.coriolis_matrix(robot, qk, qdk, method="christoffel")), k
        assert np.array_equal(qddk, nedyn.accel(robot, qk, qdk, uk)), k
    assert scaled_error(M, nedyn.inertia(robot, q, method="ne")) < FAST_VS_NE
    assert scaled_error(C, nedyn.coriolis_matrix(robot, q, qd, method="christoffel_ne")) < FAST_VS_NE


def test_broadcasting_of_q_against_qd_and_u():
    robot = nedyn.load("ur5")
    rng = np.random.default_rng(3)
    q, qd, u = rng.uniform(-2, 2, (4, 1, 6)), rng.uniform(-2, 2, (3, 6)), rng.uniform(-2, 2, (6,))
    C = nedyn.coriolis_matrix(robot, q, qd, method="christoffel")
    qdd = nedyn.accel(robot, q, qd, u)
    assert C.shape == (4, 3, 6, 6) and qdd.shape == (4, 3, 6)
    assert np.array_equal(C[2, 1], nedyn.coriolis_matrix(robot, q[2, 0], qd[1], method="christoffel"))
    assert np.array_equal(qdd[2, 1], nedyn.accel(robot, q[2, 0], qd[1], u))


def test_motor_inertia_is_on_the_diagonal():
    robot = nedyn.load("puma560")
    q = np.random.default_rng(4).uniform(-2, 2, (3, 6))
    difference = nedyn.inertia(robot, q) - nedyn.inertia(robot.rigid_body(), q)
    # M_ii = S_i . Ic_i S_i + G^2 Jm: the difference is G^2 Jm up to the rounding of that sum
    diagonal = np.broadcast_to(np.diag(robot.reflected_motor_inertia), difference.shape)
    assert scaled_error(difference, diagonal) < 4 * np.finfo(float).eps


def test_inertia_derivative_takes_the_fast_path_exactly():
    robot = nedyn.load("stanford")
    q, qd, _ = random_states(robot.n, 5)
    h = nedyn.factorisation.COMPLEX_STEP
    exact = nedyn.inertia(robot, q + 1j * h * qd, method="ne").imag / h
    assert scaled_error(nedyn.inertia_derivative(robot, q, qd), exact) < FAST_VS_NE


def test_unknown_inertia_method_is_refused():
    with pytest.raises(ValueError, match="method must be 'crba' or 'ne'"):
        nedyn.inertia(nedyn.load("planar2r"), np.zeros(2), method="lagrange")


def point_mass_on_a_slider() -> nedyn.DHTable:
    """A massless revolute joint carrying a point mass on a prismatic joint across its
    axis: M11 = m q2^2, singular exactly at q2 = 0."""
    inertia = ((0.0, 0.0, 0.0),) * 3
    return nedyn.DHTable(name="slider", convention="standard", joints=(
        nedyn.DHJoint(type="revolute", a=0.0, alpha=np.pi / 2, inertia=inertia),
        nedyn.DHJoint(type="prismatic", a=0.0, alpha=0.0, mass=2.0, inertia=inertia)))


def test_accel_names_the_first_sample_where_m_is_singular():
    robot = nedyn.robot_from_dh(point_mass_on_a_slider())
    q = np.array([[0.3, 1.0], [0.1, 0.5], [0.2, 0.0], [0.0, 0.0]])
    zero = np.zeros_like(q)
    assert scaled_error(nedyn.inertia(robot, q[:2]), [np.diag([2.0, 2.0]), np.diag([0.5, 2.0])]) < ROUNDING
    with pytest.raises(ValueError, match="M\\(q\\) is not positive definite at sample 2 of the batch"):
        nedyn.accel(robot, q, zero, zero)
    with pytest.raises(ValueError, match="M\\(q\\) is not positive definite at sample 1 of the batch"):
        nedyn.accel(robot, q[[1, 3, 2, 0]].reshape(2, 2, 2), zero.reshape(2, 2, 2), zero.reshape(2, 2, 2))
    qdd = nedyn.accel(robot, q[:2], zero[:2], np.ones((2, 2)))
    assert scaled_error(qdd, [[0.5, 0.5], [2.0, 0.5]]) < ROUNDING


def test_accel_of_a_nan_state_is_nan_not_an_error():
    """As before the CRBA: a NaN state propagates (M is not known to be singular there)."""
    robot = nedyn.load("ur5")
    q = np.zeros((3, 6))
    q[1, 2] = np.nan
    qdd = nedyn.accel(robot, q, np.zeros((3, 6)), np.zeros((3, 6)))
    assert np.isnan(qdd[1]).all() and np.isfinite(qdd[[0, 2]]).all()


def loadable_catalogue():
    """Every catalogue model nedyn loads, with a fixed base (an MJCF's free joint welded)."""
    for name in catalogue():
        try:
            yield nedyn.load(name, base="fixed")
        except nedyn.ModelError:
            continue


def test_every_catalogue_model_agrees_with_the_ne_methods():
    count = 0
    for robot in loadable_catalogue():
        rng = np.random.default_rng(robot.n)
        q, qd, u = rng.uniform(-2, 2, (3, 4, robot.n))
        check_terms(robot, q, qd, 20 * u, "catalogue")
        count += 1
    assert count >= 70
    worst = {k[1]: v for k, v in findings.WORST.items() if k[0] == "fast vs NE, catalogue"}
    findings.LINES.append(f"composite terms vs NE methods on {count} catalogue models: " + ", ".join(
        f"{quantity} {error:.1e} ({model})" for quantity, (error, model) in sorted(worst.items())))
