"""The reference engines behind one interface: what each answers on every model, and
agreement with nedyn within each engine's budget."""

import numpy as np
import pytest

import engine_check
import findings
import nedyn
import reference
from nedyn.catalogue import catalogue
from reference.published import figures

ENGINE_MODES = [(name, mode) for name in reference.names() for mode in reference.engine(name).modes]

# the built-in DH models and ten example-robot-data robots of different shapes: chains,
# trees, hands, quadrupeds, humanoids, continuous and prismatic joints
AGREEMENT_MODELS = ["planar2r", "puma560", "puma560akb", "stanford",
                    "ur5", "panda", "xarm7", "double_pendulum_continuous", "allegro_right_hand",
                    "solo12", "talos_reduced", "tiago", "pr2", "baxter"]


def _states(robot, seed=7, batch=5):
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-2, 2, (batch, robot.n)) for _ in range(3))


def test_every_engine_answers_or_says_why_on_every_model():
    """Each engine in each mode either answers (inverse dynamics at a state) or raises
    Unsupported with a reason: never another exception. The table goes to the figures."""
    table, counts, loaded, outcomes = [], {}, [], {}
    for name in catalogue():
        try:
            robot = nedyn.load(name)
        except nedyn.ModelError:
            continue              # refused by nedyn itself (tests/library/test_urdf_catalogue.py)
        loaded.append(robot)
        row = []
        for engine_name, mode in ENGINE_MODES:
            engine = reference.engine(engine_name)
            try:
                with engine.load(robot, mode) as instance:
                    if engine_name == "published":
                        state = instance.states("inverse_dynamics") or instance.states("gravity")
                        assert state, "published instance without figures"
                    else:
                        q, v = np.zeros(robot.nq), np.zeros(robot.nv)
                        if robot.floating:      # an MJCF's free joint: the identity quaternion
                            q[6] = 1.0
                        assert np.all(np.isfinite(instance.inverse_dynamics(q, v, v)))
                outcome = "answers"
            except reference.Unsupported as e:
                assert str(e), (name, engine_name, mode)
                outcome = "-"
            counts[engine_name, mode] = counts.get((engine_name, mode), 0) + (outcome == "answers")
            outcomes[robot.path, engine_name, mode] = outcome
            row.append("x" if outcome == "answers" else "-")
        table.append(f"  {name:<28} " + " ".join(f"{c:^9}" for c in row))
    header = "  " + " " * 29 + " ".join(f"{e[:3] + '/' + m[:3]:^9}" for e, m in ENGINE_MODES)
    findings.LINES.append("engines on every model (x answers, - Unsupported with a reason):")
    findings.LINES.extend([header] + table)
    findings.LINES.append("  answers: " + ", ".join(f"{e} {m} {k}" for (e, m), k in counts.items()))
    urdfs = [r for r in loaded if str(r.path).endswith(".urdf")]
    mjcf = [r for r in loaded if str(r.path).endswith(".xml")]
    with_figures = [r for r in loaded if figures(r.name)]
    # every URDF nedyn loads, and the MJCF models but those with other moving bodies of the world, which
    # Pinocchio's MJCF reader leaves out (tests/engines/test_mjcf_engines.py)
    assert counts["pinocchio", "native"] == len(urdfs) + len(mjcf) - 7     # ball_in_cup, finger, manipulator, stacker,
    #                                                                         pusher, pusher_v5, gymnasium_reacher
    assert all(outcomes[r.path, "mujoco", "native"] == "answers" for r in mjcf)      # MuJoCo reads every one
    assert counts["rtb", "native"] == len(nedyn.builtin_models())             # every built-in DH model
    assert counts["published", "native"] == len(with_figures) >= 2            # puma560, planar2r


@pytest.mark.parametrize("engine_name,mode", ENGINE_MODES, ids=[f"{e}-{m}" for e, m in ENGINE_MODES])
@pytest.mark.parametrize("model", AGREEMENT_MODELS)
def test_engine_agrees_with_nedyn(model, engine_name, mode):
    robot = nedyn.load(model)
    engine = reference.engine(engine_name)
    try:
        instance = engine.load(robot, mode)
    except reference.Unsupported as e:
        pytest.skip(f"Unsupported: {e}")
    with instance:
        if engine_name == "published":
            errors = engine_check.published_errors(instance)
        else:
            errors = engine_check.errors(instance, *_states(robot))
    assert errors
    if max(errors.values()) <= engine.budget:
        for quantity, error in errors.items():
            findings.record_worst(f"{engine_name} {mode} vs nedyn", quantity, error, model)
        return
    # an engine that reads the file as written may change it (PyBullet's 1 kg default, its
    # zeroing of inertias): then the harness must name what it did, link by link
    from reference.check import build_case, check_case

    records = check_case(build_case(model, 2, 0), (engine_name, "pinocchio"), (mode,)).records
    disagreeing = [r for r in records if r.engine == engine_name and r.disagrees]
    assert mode == "native" and disagreeing, (errors, engine.budget_reason)
    for r in disagreeing:
        assert r.status == "engine-outlier" and r.cause != "unexplained" and "link" in r.cause, (r.key, r.cause)


@pytest.mark.parametrize("engine_name,mode", ENGINE_MODES)
def test_results_do_not_depend_on_what_was_loaded_before(engine_name, mode):
    """The same robot first and last in a sequence of others gives the same numbers (the
    engines that read URDF robots; the DH engines have their own test below)."""
    engine = reference.engine(engine_name)
    try:
        engine.load(nedyn.load("ur5"), mode).close()
    except reference.Unsupported as e:
        pytest.skip(f"Unsupported: {e}")
    q, qd, qdd = _states(nedyn.load("ur5"))
    answers = []
    for name in ["ur5", "talos_reduced", "panda", "xarm7", "ur5"]:
        with engine.load(nedyn.load(name), mode) as instance:
            if name == "ur5":
                answers.append((instance.inverse_dynamics(q, qd, qdd), instance.mass_matrix(q)))
            else:
                r = instance.robot
                instance.inverse_dynamics(*_states(r))
    assert np.array_equal(answers[0][0], answers[1][0]) and np.array_equal(answers[0][1], answers[1][1])


@pytest.mark.parametrize("engine_name", ["rtb", "rtb_python"])
def test_rtb_agrees_on_dh_robots_after_loading_others(engine_name):
    engine = reference.engine(engine_name)
    robot = nedyn.load("puma560")
    q, qd, qdd = _states(robot)
    first = engine.load(robot).inverse_dynamics(q, qd, qdd)
    for name in ("stanford", "puma560akb", "planar2r"):
        engine.load(nedyn.load(name)).gravity(np.zeros(nedyn.load(name).n))
    assert np.array_equal(engine.load(robot).inverse_dynamics(q, qd, qdd), first)


def test_engines_name_and_version():
    for name in reference.names():
        engine = reference.engine(name)
        assert engine.name == name and engine.version and engine.budget_reason
    with pytest.raises(ValueError, match="unknown engine 'bullet'"):
        reference.engine("bullet")


def test_unsupported_quantity_says_why():
    with reference.engine("published").load(nedyn.load("puma560"), "native") as instance:
        with pytest.raises(reference.Unsupported, match="published has no mass matrix"):
            instance.mass_matrix(np.zeros(6))
    with pytest.raises(reference.Unsupported, match="comes from a DH table: use the canonical mode"):
        reference.engine("pinocchio").load(nedyn.load("puma560"), "native")
    with pytest.raises(reference.Unsupported, match="DH robots only"):
        reference.engine("rtb").load(nedyn.load("ur5"))
    with pytest.raises(reference.Unsupported, match="no published figures are stored for 'ur5'"):
        reference.engine("published").load(nedyn.load("ur5"))
    with pytest.raises(reference.Unsupported, match="has no 'canonical' mode"):
        reference.engine("rtb").load(nedyn.load("puma560"), "canonical")


@pytest.mark.parametrize("engine_name", ["mujoco", "pybullet"])
def test_engines_without_a_coriolis_matrix_give_kawasakis_from_their_bias_labelled(engine_name):
    """MuJoCo and PyBullet expose no Coriolis matrix: the adapter derives the Christoffel C by
    Kawasaki's formula over their bias forces, and the record says it is derived."""
    from reference.check.compare import compare
    from reference.check.sampling import sample

    robot = nedyn.load("ur5")
    engine = reference.engine(engine_name)
    assert "coriolis_matrix" in engine.derived
    with engine.load(robot, "native") as instance:
        record = compare(instance, "coriolis_matrix", sample(robot, 2, 0), "ur5")
    assert record.status == "agree" and record.max_rel_err <= engine.budget
    assert record.evidence == {"derived witness": engine.derived["coriolis_matrix"]}
