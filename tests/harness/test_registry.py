"""The engine registry: an engine is one adapter and one registry entry. A small extra
engine registered here runs through `nedyn check` like the real ones: its records, its
verdicts, its crashes and hangs, its version in the JSON."""

import faulthandler
import importlib
import json
import os
import signal
import time

import numpy as np
import pytest

import nedyn
import reference
from nedyn.cli import main
from nedyn.quantities import QUANTITIES
from reference.base import DYNAMICS, PARSING, Engine, Instance


class NedynItselfEngine(Engine):
    """An engine that answers with nedyn's own functions on nedyn's Robot (an 'engine'
    that cannot disagree): gravity and inverse dynamics only, canonical mode only."""

    name = "selfcheck"
    package = "numpy"
    modes = ("canonical",)
    witnesses = {"canonical": frozenset({DYNAMICS})}
    quantities = frozenset({"gravity", "inverse_dynamics"})
    compared_with = "robot"

    def __init__(self, wrong_by: float = 0.0, fault: str | None = None):
        self.wrong_by, self.fault = wrong_by, fault
        if fault == "nan":
            self.wrong_by = float("nan")

    def refusal(self, robot, mode):
        if self.fault == "refuse":
            return f"selfcheck refuses {robot.name}"
        if self.fault == "refusal raises":
            raise RuntimeError("selfcheck cannot tell")
        return super().refusal(robot, mode)

    def _open(self, robot, mode):
        if self.fault in ("crash", "refuse"):       # a refused robot is never opened: it would crash
            faulthandler.disable()          # pytest's handler would print this process's stack
            os.kill(os.getpid(), signal.SIGSEGV)
        if self.fault == "hang":
            time.sleep(1e6)
        return NedynItselfInstance(self, robot, mode)


class NedynItselfInstance(Instance):
    def _gravity(self, q):
        return nedyn.gravity(self.robot, q) * (1 + self.engine.wrong_by)

    def _inverse_dynamics(self, q, qd, qdd):
        return nedyn.ne(self.robot, q, qd, qdd)


def engine_class(**options):
    """NedynItselfEngine with fixed options, as a registrable class."""
    return type("Configured", (NedynItselfEngine,), {"__init__": lambda self: NedynItselfEngine.__init__(self, **options)})


@pytest.fixture
def registered():
    def register(**options):
        reference.register("selfcheck", engine_class(**options))
    yield register
    reference.unregister("selfcheck")


def check_json(tmp_path, capsys, *argv) -> tuple:
    out = tmp_path / "check.json"
    status = main(["check", *argv, "--samples", "2", "--json", str(out)])
    capsys.readouterr()
    return status, json.loads(out.read_text())


def test_an_extra_engine_is_one_registry_entry(tmp_path, capsys, registered):
    registered()
    assert "selfcheck" in reference.names()
    status, doc = check_json(tmp_path, capsys, "ur5", "--engines", "selfcheck,pinocchio")
    assert status == 0
    mine = {r["quantity"]: r for r in doc["records"] if r["engine"] == "selfcheck"}
    assert set(mine) == set(QUANTITIES)                       # every quantity, answered or not
    assert mine["gravity"]["status"] == "agree" and mine["gravity"]["max_rel_err"] == 0.0
    assert mine["mass_matrix"]["status"] == "unsupported" and mine["mass_matrix"]["cause"] == \
        "selfcheck has no mass matrix"
    assert doc["versions"]["selfcheck"] == np.__version__     # from its declared package


def test_an_extra_engine_that_disagrees_is_outvoted_and_diagnosed(tmp_path, capsys, registered):
    registered(wrong_by=1e-6)
    status, doc = check_json(tmp_path, capsys, "ur5", "--engines", "selfcheck,pinocchio")
    record = next(r for r in doc["records"] if r["engine"] == "selfcheck" and r["quantity"] == "gravity")
    # a canonical disagreement is about algorithms: Pinocchio (both modes) agrees with nedyn
    assert status == 0 and record["status"] == "engine-outlier" and record["cause"] == "unexplained"
    assert record["evidence"]["witnesses agreeing with nedyn"] == ["pinocchio canonical", "pinocchio native"]


@pytest.mark.parametrize("fault,reason", [
    ("crash", "the selfcheck process died (SIGSEGV) while checking ur5"),
    ("hang", "the selfcheck process did not finish within 3 s on ur5"),
])
def test_an_engine_that_crashes_or_hangs_costs_only_its_records(tmp_path, capsys, registered, fault, reason):
    registered(fault=fault)
    status, doc = check_json(tmp_path, capsys, "ur5", "planar2r", "--timeout", "3",
                             "--engines", "selfcheck,pinocchio")
    assert status == 0
    broken = [r for r in doc["records"] if r["engine"] == "selfcheck"]
    assert len(broken) == 2 * len(QUANTITIES)                 # both models, every quantity
    assert all(r["status"] == "unsupported" and r["cause"] == reason.replace("ur5", r["model"])
               for r in broken)
    others = [r for r in doc["records"] if r["model"] == "ur5" and r["engine"] == "pinocchio" and r["mode"] == "native"]
    assert {r["status"] for r in others} == {"agree"}         # the run went on


def test_a_refusal_is_decided_without_a_process(tmp_path, capsys, registered, monkeypatch):
    """Engine.refusal is asked in the main process: a refused robot is never opened (this
    engine's _open would crash), and no process is forked for it."""
    run_module = importlib.import_module("reference.check.run")     # reference.check.run is also a function
    forked = []
    isolated = run_module._isolated
    monkeypatch.setattr(run_module, "_isolated", lambda tasks, *a: forked.extend(tasks) or isolated(tasks, *a))
    registered(fault="refuse")
    status, doc = check_json(tmp_path, capsys, "ur5", "--engines", "selfcheck,pinocchio")
    mine = [r for r in doc["records"] if r["engine"] == "selfcheck"]
    assert status == 0 and len(mine) == len(QUANTITIES)
    assert all(r["status"] == "unsupported" and r["cause"] == "selfcheck refuses ur5" and not r.get("evidence")
               for r in mine)
    assert [engine for _, engine, _ in forked] == ["pinocchio"]


def test_a_refusal_that_raises_is_reported_by_the_engine_process(tmp_path, capsys, registered):
    registered(fault="refusal raises")
    status, doc = check_json(tmp_path, capsys, "ur5", "--engines", "selfcheck,pinocchio")
    mine = [r for r in doc["records"] if r["engine"] == "selfcheck"]
    assert status == 0 and {r["cause"] for r in mine} == \
        {"the check of selfcheck on ur5 failed: RuntimeError: selfcheck cannot tell"}
    assert {r["evidence"]["fault"] for r in mine} == {"error"}


def test_an_unknown_engine_is_refused_with_the_registered_names(capsys, registered):
    registered()
    assert main(["check", "ur5", "--engines", "bullet"]) == 2
    err = capsys.readouterr().err
    assert "unknown engine 'bullet'" in err and "selfcheck" in err


def test_a_nan_answer_of_an_engine_is_never_an_agreement(tmp_path, capsys, registered):
    registered(fault="nan")
    status, doc = check_json(tmp_path, capsys, "ur5", "--engines", "selfcheck,pinocchio")
    record = next(r for r in doc["records"] if r["engine"] == "selfcheck" and r["quantity"] == "gravity")
    assert record["status"] == "engine-outlier" and record["max_rel_err"] != record["max_rel_err"]   # nan
    assert record["cause"].startswith("selfcheck's answer is not finite (nan or inf) at ")
    assert status == 0                     # an engine's fault: nedyn is not blamed


class BrokenEngine(NedynItselfEngine):
    """An engine whose module cannot be imported (a broken installation)."""

    name = "broken"
    requires = ("nedyn_test_no_such_module",)


def test_an_engine_that_cannot_be_imported_is_an_installation_error(capsys):
    reference.register("broken", BrokenEngine)
    try:
        for argv in (["check", "ur5", "--engines", "broken,pinocchio"], ["check", "ur5"]):
            assert main(argv) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and "engine 'broken' cannot be imported (ModuleNotFoundError: No module " \
                "named 'nedyn_test_no_such_module')" in err and "--engines" in err
        assert main(["check", "ur5", "--engines", "pinocchio", "--samples", "2"]) == 0    # left out: fine
        capsys.readouterr()
    finally:
        reference.unregister("broken")


class NativeWitness(NedynItselfEngine):
    """An engine that says it read the file itself (a witness of the parsing)."""

    modes = ("native",)
    witnesses = {"native": frozenset({PARSING, DYNAMICS})}


@pytest.mark.parametrize("wrong_by,status", [((1e-6, 1e-6), "nedyn-fails"), ((1e-6, -1e-6), "witnesses-disagree")])
def test_witnesses_against_nedyn_are_weighed_against_each_other(tmp_path, capsys, wrong_by, status):
    """Two independent witnesses that both disagree with nedyn: if they say the same, nedyn
    fails; if they contradict each other, the gate fails without blaming nedyn."""
    names = ("witness_a", "witness_b")
    for name, by in zip(names, wrong_by):
        reference.register(name, type(name, (NativeWitness,), {
            "name": name, "__init__": lambda self, by=by: NativeWitness.__init__(self, wrong_by=by)}))
    try:
        code, doc = check_json(tmp_path, capsys, "ur5", "--engines", ",".join(names))
    finally:
        for name in names:
            reference.unregister(name)
    assert code == 1
    gravity = [r for r in doc["records"] if r["quantity"] == "gravity" and r["engine"] in names]
    assert [r["status"] for r in gravity] == [status, status]
    if status == "nedyn-fails":
        assert gravity[0]["evidence"]["witnesses agreeing with each other against nedyn"] == \
            ["witness_a native", "witness_b native"]
    else:
        assert gravity[0]["cause"].startswith("the witnesses contradict each other and none agrees with nedyn: "
                                              "witness_a native and witness_b native differ by 2e-06")
    assert all(r["status"] == "agree" for r in doc["records"] if r["quantity"] == "inverse_dynamics")


class _BothWrong(NedynItselfEngine):
    """Wrong on gravity and inverse dynamics (unless built right); its one ablation, the
    engine built right, may explain inverse dynamics only."""

    def __init__(self, right: bool = False):
        super().__init__(wrong_by=0.0 if right else 1e-6)

    def ablations(self, robot, mode):
        from reference.base import Ablation
        return [Ablation("a fault of its inverse dynamics alone", {"right": True}, mode, None, "engine",
                         frozenset({"inverse_dynamics"}))]

    def _open(self, robot, mode):
        return _BothWrongInstance(self, robot, mode)


class _BothWrongInstance(NedynItselfInstance):
    def _inverse_dynamics(self, q, qd, qdd):
        return nedyn.ne(self.robot, q, qd, qdd) * (1 + self.engine.wrong_by)


def test_an_ablation_explains_only_the_quantities_it_names():
    """A rebuild that happens to remove every disagreement is the cause of those it names only
    (Pinocchio's composite-joint Coriolis ablation must not excuse its gravity)."""
    from reference.check import build_case
    from reference.check.compare import compare
    from reference.check.run import _diagnose

    case = build_case("ur5", 2, 0)
    engine = _BothWrong()
    with engine.load(case.robot, "canonical") as instance:
        found = [compare(instance, q, case.states, case.label) for q in ("gravity", "inverse_dynamics")]
    assert all(r.disagrees for r in found)
    gravity, inverse = _diagnose(found, case, engine, "canonical")
    assert inverse.cause.startswith("a fault of its inverse dynamics alone")
    assert gravity.cause is None
