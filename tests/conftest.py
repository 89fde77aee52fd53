"""The test suite: tests/library (nedyn), tests/engines (reference/ adapters), tests/harness
(reference/check, nedyn check), tests/support (what they share, importable by module name).

Hypothesis profiles: a deterministic one for CI (the default) and a thorough one.

Select with NEDYN_HYPOTHESIS_PROFILE=thorough (or ci, dev, fuzz).
"""

import os
import sys

from hypothesis import HealthCheck, settings

# shared test support (strategies, tolerances, robot texts, reference helpers): tests/support
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "support"))

settings.register_profile(
    "ci", max_examples=40, derandomize=True, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=100, deadline=None)
settings.register_profile(
    "thorough", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# the loader fuzz tests once, long: NEDYN_HYPOTHESIS_PROFILE=fuzz python -m pytest -k fuzzed
settings.register_profile(
    "fuzz", max_examples=10_000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("NEDYN_HYPOTHESIS_PROFILE", "ci"))


def pytest_terminal_summary(terminalreporter):
    """Print the figures the tests measured (tests/findings.py)."""
    import findings

    if not (findings.LINES or findings.WORST):
        return
    terminalreporter.section("nedyn figures")
    for line in findings.LINES:
        terminalreporter.write_line(line)
    for (comparison, quantity), (error, model) in sorted(findings.WORST.items()):
        terminalreporter.write_line(f"worst {comparison} {quantity}: {error:.2e} ({model})")
