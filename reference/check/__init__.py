"""The cross-check harness behind ``nedyn check``: read each model once into a case,
sample states, ask nedyn and every engine the same questions, turn each comparison into
a record, decide who is out of line and why, and write the summary, JSON, baseline and
report."""

from .cases import Case, build_case, default_cases
from .compare import Record
from .run import ModelResult, check_case, run

__all__ = ["Case", "ModelResult", "Record", "build_case", "check_case", "default_cases", "run"]
