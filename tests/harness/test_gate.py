"""The gate as pytest: every comparison of `nedyn check` on the default set is a test,
with an id that carries the model, engine, mode and quantity, so that
`pytest -k puma560` runs every check of the Puma 560 across engines.

A test fails when its record is `nedyn-fails`; an engine outlier is a finding about the
engine and passes (the summary and the report show it); `unsupported` passes with its
reason."""

import pytest

import nedyn
import reference
from reference.check.cli import default_models
from reference.check.compare import QUANTITIES, SELF_CHECKS
from reference.check.run import check_model

SAMPLES, SEED = 4, 0
_CACHE: dict = {}


def _cases():
    cases = []
    for model in default_models():
        cases += [(model, "nedyn", "identity", q) for q in SELF_CHECKS]
        for name in reference.NAMES:
            for mode in reference.engine(name).modes:
                cases += [(model, name, mode, q) for q in QUANTITIES]
    return cases


def _records(model: str) -> dict:
    if model not in _CACHE:
        result = check_model(model, reference.NAMES, ("native", "canonical"), SAMPLES, SEED)
        _CACHE[model] = {(r.engine, r.mode, r.quantity): r for r in result.records}
    return _CACHE[model]


@pytest.mark.parametrize("model,engine,mode,quantity", _cases(), ids=lambda x: x)
def test_gate(model, engine, mode, quantity):
    record = _records(model)[engine, mode, quantity]
    if record.status == "unsupported":
        assert record.cause, "an unsupported comparison must say why"
        return
    assert record.status != "nedyn-fails", (
        f"{record.key}: {record.max_rel_err:.2e} > {record.budget:.0e} at {record.worst_state}, "
        f"joint {record.worst_joint}; {record.cause}; {record.evidence}")


def test_gate_covers_every_default_model():
    assert len(default_models()) == len([n for n in nedyn.catalogue.catalogue()]) - 3   # ur3, 2 without joints
