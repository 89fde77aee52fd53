"""The verdict weighs the witnesses against each other: nedyn fails only where the
witnesses that disagree with it agree among themselves; witnesses that contradict each
other fail the gate without blaming anyone; published figures that the file's own
independent readings contradict mean the file is not the published model."""

import dataclasses

import numpy as np

from nedyn.quantities import QUANTITIES
from reference.check.compare import Deviation, Record
from reference.check.verdict import GATE_FAILS, decide

LABELS = ("state #0", "state #1")
GRAVITY = np.array([[0.0, 30.0, 6.0], [0.0, 20.0, 3.0]])      # nedyn's answer, two states


def record(engine, mode, off_by=None, budget=1e-12, **fields):
    """An engine's gravity record that says nedyn is off by off_by (None: it agrees)."""
    if off_by is None:
        return Record("m", engine, mode, "gravity", max_rel_err=1e-16, budget=budget, **fields)
    diff = np.broadcast_to(np.asarray(off_by, dtype=float), GRAVITY.shape)
    scale = np.maximum(1.0, np.abs(GRAVITY).max(axis=1))
    rel = float((np.abs(diff).max(axis=1) / scale).max())
    return Record("m", engine, mode, "gravity", max_rel_err=rel, budget=budget,
                  deviation=Deviation(LABELS, diff, scale), **fields)


def statuses(records):
    return {f"{r.engine} {r.mode}": r for r in decide(records)}


def test_independent_witnesses_that_agree_with_each_other_fail_nedyn():
    out = statuses([record("pinocchio", "native", [0, 1e-3, 0]), record("mujoco", "native", [0, 1e-3, 0]),
                    record("mujoco", "canonical")])
    for name in ("pinocchio native", "mujoco native"):
        assert out[name].status == "nedyn-fails" and out[name].cause == "unexplained"
        assert out[name].evidence["witnesses agreeing with each other against nedyn"] == \
            ["mujoco native", "pinocchio native"]


def test_independent_witnesses_that_contradict_each_other_blame_nobody_but_fail_the_gate():
    out = statuses([record("pinocchio", "native", [0, 1e-3, 0]), record("mujoco", "native", [0, -2e-3, 0]),
                    record("pinocchio", "canonical")])
    for name in ("pinocchio native", "mujoco native"):
        r = out[name]
        assert r.status == "witnesses-disagree" and r.status in GATE_FAILS
        assert r.cause.startswith("the witnesses contradict each other and none agrees with nedyn: "
                                  "mujoco native and pinocchio native differ by 0.00015 (budget 1e-12)")
        assert r.evidence["witnesses contradicting each other"] == ["mujoco native vs pinocchio native: 0.00015"]
    # a canonical build is no witness of the parsing: it cannot settle a native contradiction
    assert out["pinocchio canonical"].status == "agree"


def test_one_independent_witness_that_agrees_makes_the_others_outliers():
    out = statuses([record("pinocchio", "native", [0, 1e-3, 0]), record("mujoco", "native", [0, -2e-3, 0]),
                    record("pybullet", "native")])
    assert {out[n].status for n in ("pinocchio native", "mujoco native")} == {"engine-outlier"}
    assert out["mujoco native"].evidence["witnesses agreeing with nedyn"] == ["pybullet native"]


def test_witnesses_compare_on_their_common_states_within_the_larger_budget():
    # within PyBullet's looser budget of each other: the same finding
    out = statuses([record("pinocchio", "native", [0, 1e-3, 0]),
                    record("pybullet", "native", [0, 1e-3 + 1e-11, 0], budget=1e-9)])
    assert {r.status for r in out.values()} == {"nedyn-fails"}
    # a witness explained by a convention of its own does not testify
    engine_side = record("pybullet", "native", [0, 5.0, 0], cause="PyBullet gives 1 kg",
                         evidence={"explains": "engine"})
    out = statuses([record("pinocchio", "native", [0, 1e-3, 0]), engine_side])
    assert out["pinocchio native"].status == "nedyn-fails" and out["pybullet native"].status == "engine-outlier"


def test_a_canonical_disagreement_is_weighed_among_every_witness_of_the_algorithms():
    out = statuses([record("pinocchio", "canonical", [0, 1e-3, 0]), record("mujoco", "canonical", [0, 1e-3, 0])])
    assert {r.status for r in out.values()} == {"nedyn-fails"}
    out = statuses([record("pinocchio", "canonical", [0, 1e-3, 0]), record("mujoco", "canonical", [1e-3, 0, 0])])
    assert {r.status for r in out.values()} == {"witnesses-disagree"}


def test_published_figures_contradicted_by_the_files_own_readings_mean_another_model():
    figures = Record("m", "published", "native", "gravity", max_rel_err=5e-3, budget=5e-7)
    out = statuses([figures, record("rtb", "native"), record("pinocchio", "canonical")])
    assert out["published native"].status == "not-published-model" and "not-published-model" in GATE_FAILS
    assert out["published native"].evidence["independent readings agreeing with nedyn"] == ["rtb native"]
    # a canonical build shares nedyn's reading: it cannot say the file differs from the figures
    assert statuses([figures, record("pinocchio", "canonical")])["published native"].status == "nedyn-fails"
    # the file's own reading also disagrees with nedyn: nedyn fails (figures are decisive)
    out = statuses([figures, record("rtb", "native", [0, 1e-3, 0])])
    assert out["published native"].status == "nedyn-fails"
    assert out["published native"].cause == "nedyn disagrees with the published figures"


def test_the_witness_count_leaves_out_what_the_model_does_not_define():
    from reference.check.output import witness_lines
    from reference.check.run import ModelResult

    undefined = Record("arm", "pinocchio", "native", "forward_dynamics", status="unsupported",
                       cause="forward dynamics is undefined", evidence={"undefined": "M(q) is singular"})
    answered = [record("pinocchio", "native"), record("mujoco", "canonical")]
    thin = [dataclasses.replace(record("pinocchio", "native"), model="hand", quantity="mass_matrix")]
    results = [ModelResult("arm", answered + [undefined], [], {}), ModelResult("hand", thin, [], {})]
    lines = witness_lines(results)
    # arm: gravity by two engines, forward dynamics undefined, the others by none; hand: mass_matrix by one
    cells = 2 * len(QUANTITIES) - 1
    assert lines[0].endswith(f"; {cells - 1} of {cells} model x quantity cells rest on fewer than two")
    assert "    arm inverse_dynamics: none" in lines and "    arm gravity: mujoco, pinocchio" not in lines
    assert lines[-1] == ("    undefined at every sampled state, so not counted: forward_dynamics on 1 model (arm; the "
                         "records say why)")
