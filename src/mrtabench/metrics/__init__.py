"""The trial recorder (the only writer of counters) and the trial record."""

from .record import RECORD_COLUMNS, TrialResult, gini
from .recorder import Recorder

__all__ = ["RECORD_COLUMNS", "Recorder", "TrialResult", "gini"]
