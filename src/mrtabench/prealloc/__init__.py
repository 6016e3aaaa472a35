"""The synchronous pre-allocation protocol: a static routing problem in rounds.

Definition: docs/benchmark.md, "Synchronous pre-allocation"; details: docs/prealloc.md.
"""

from .observer import StabilityObserver, is_viable
from .protocol import PREALLOC_COLUMNS, PreallocSpec, run_prealloc

__all__ = ["PREALLOC_COLUMNS", "PreallocSpec", "StabilityObserver", "is_viable", "run_prealloc"]
