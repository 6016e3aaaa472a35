"""The synchronous pre-allocation protocol (SPEC 8): a static routing problem in rounds."""

from .observer import StabilityObserver, is_viable
from .protocol import PREALLOC_COLUMNS, PreallocSpec, run_prealloc

__all__ = ["PREALLOC_COLUMNS", "PreallocSpec", "StabilityObserver", "is_viable", "run_prealloc"]
