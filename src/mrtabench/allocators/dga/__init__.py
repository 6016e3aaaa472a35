"""DGA, the Decentralized Genetic Algorithm (Patel et al. 2020), as a subpackage.

Its rules and choices: docs/allocators_matching_evolutionary.md, "DGA".

Modules: :mod:`.allocator` (the allocator and its protocol), :mod:`.plans` (team plans,
prefix-delta messages, the receiver's mirror, the planning snapshot), :mod:`.search`
(configuration and its defaults, the two backends, one update), :mod:`.ops` (the plain
reference GA operators), :mod:`.fast` (the Numba fast path, tested equal to
:mod:`.ops`; a facade over :mod:`.kernels`, one module per GA stage) and :mod:`.snapshot`
(compiled helpers of the planning snapshot).
"""

from .allocator import DGA
from .plans import DgaPrefixDelta, TeamPlan
from .search import DgaConfig

__all__ = ["DGA", "DgaConfig", "DgaPrefixDelta", "TeamPlan"]
