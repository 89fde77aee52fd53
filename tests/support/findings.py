"""Figures the tests measure, printed at the end of the run (see conftest.py)."""

LINES: list = []
WORST: dict = {}    # (comparison, quantity) -> (error, model)


def record_worst(comparison: str, quantity: str, error: float, model: str) -> None:
    key = (comparison, quantity)
    if key not in WORST or error > WORST[key][0]:
        WORST[key] = (error, model)
