"""The gate as pytest: every comparison of `nedyn check` on the default set is a test,
with an id that carries the model, engine, mode and quantity, so that
`pytest -k puma560` runs every check of the Puma 560 across engines.

A test fails when its record fails the gate (`nedyn-fails`, `witnesses-disagree`,
`not-published-model`: reference.check.verdict.GATE_FAILS); an engine outlier is a finding about the
engine and passes (the summary and the report show it); `unsupported` is skipped with its
reason. Each test carries the record's status, errors and cause as properties (pytest
--junitxml writes them beside the test)."""

import pytest

import reference
from nedyn.catalogue import catalogue
from nedyn.quantities import QUANTITIES
from reference.check import check_case, default_cases
from reference.check.compare import IDENTITY_ENGINE, IDENTITY_MODE, SELF_CHECKS
from reference.check.verdict import GATE_FAILS

SAMPLES, SEED = 4, 0
CASES = {case.label: case for case in default_cases(SAMPLES, SEED)}
_RECORDS: dict = {}


def _ids():
    ids = []
    for label in CASES:
        ids += [(label, IDENTITY_ENGINE, IDENTITY_MODE, q) for q in SELF_CHECKS]
        for name in reference.names():
            for mode in reference.engine(name).modes:
                ids += [(label, name, mode, q) for q in QUANTITIES]
    return ids


def _records(label: str) -> dict:
    if label not in _RECORDS:
        result = check_case(CASES[label], reference.names(), ("native", "canonical"))
        _RECORDS[label] = {(r.engine, r.mode, r.quantity): r for r in result.records}
    return _RECORDS[label]


@pytest.mark.parametrize("model,engine,mode,quantity", _ids(), ids=lambda x: x)
def test_gate(model, engine, mode, quantity, record_property):
    record = _records(model)[engine, mode, quantity]
    for name in ("status", "max_rel_err", "max_abs_err", "budget", "worst_state", "worst_joint", "cause"):
        record_property(name, getattr(record, name))          # in --junitxml, beside the test
    if record.status == "unsupported":
        assert record.cause, "an unsupported comparison must say why"
        pytest.skip(record.cause)
    assert record.status not in GATE_FAILS, (
        f"{record.status} {record.key}: {record.max_rel_err:.2e} > {record.budget:.0e} at {record.worst_state}, "
        f"joint {record.worst_joint}; {record.cause}; {record.evidence}")


def test_gate_covers_every_model_nedyn_loads():
    """Every catalogue model is in the gate but those nedyn refuses to load, and those are
    exactly the files `nedyn models` lists as refused (no movable joint, no robot name);
    the mobile ones (legged, humanoid, flying) with their base floating too."""
    import nedyn

    refused = []
    for name in catalogue():
        try:
            nedyn.load(name)
        except nedyn.ModelError:
            refused.append(name)
    mobile = set()
    for name, entry in catalogue().items():
        try:
            if entry.mobile and nedyn.load(name, base="floating"):
                mobile.add(f"{name}@floating")      # quadrotor_base and iris_simple: a single free body
        except nedyn.ModelError:
            continue
    assert {"quadrotor_base@floating", "iris_simple@floating"} <= mobile
    # an MJCF model with a free joint is checked as its file says: floating
    free = {name for name in set(catalogue()) - set(refused) if nedyn.load(name).floating}
    assert {"ant", "fish", "humanoid_CMU"} <= free
    assert sorted(CASES) == sorted(set(catalogue()) - set(refused) - free | mobile | {f"{n}@floating" for n in free})
    assert refused and all(name not in CASES for name in refused)
