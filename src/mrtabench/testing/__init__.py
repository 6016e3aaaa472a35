"""Public conformance checks for allocators and loss models.

The checks are listed in docs/extending.md, "Worked example: greedy nearest target".

Run them on your own plugin::

    from mrtabench.testing import check_allocator
    check_allocator("my_allocator")      # raises ConformanceError naming what to fix
"""

from .conformance import (ALLOCATOR_CHECKS, LOSS_MODEL_CHECKS, ConformanceError, check_allocator,
                          check_loss_model, check_view_untouched)

__all__ = ["ALLOCATOR_CHECKS", "LOSS_MODEL_CHECKS", "ConformanceError", "check_allocator",
           "check_loss_model", "check_view_untouched"]
