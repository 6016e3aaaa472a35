"""Centralized optimal references (SPEC 12): exact DP, heuristic with bounds, record columns.

``optimal_references(scenario)`` returns the optimal open-route ``J_max*`` and
``J_sum*`` with their routes; ``add_optimal_columns(records, scenarios)`` appends
``opt_j_max``/``opt_j_sum`` and the optimality ratios to campaign records.
"""

from .columns import REFERENCE_COLUMNS, RATIO_COLUMNS, add_optimal_columns, reference_table
from .optimal import (DEFAULT_EXACT_LIMIT, EXACT, HEURISTIC, OBJECTIVES, ReferenceResult,
                      ReferenceSolution, distance_matrices, optimal_references, solve_references)

__all__ = [
    "DEFAULT_EXACT_LIMIT", "EXACT", "HEURISTIC", "OBJECTIVES", "RATIO_COLUMNS", "REFERENCE_COLUMNS",
    "ReferenceResult", "ReferenceSolution", "add_optimal_columns", "distance_matrices",
    "optimal_references", "reference_table", "solve_references",
]
