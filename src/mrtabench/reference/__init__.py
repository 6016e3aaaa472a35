"""Centralized optimal references: exact DP, heuristic with bounds, record columns.

See docs/reference_and_bandwidth.md, "Centralized optimal references".

``optimal_references(scenario)`` returns the optimal open-route ``J_max*`` and
``J_sum*`` with their routes; ``add_optimal_columns(records, scenarios)`` appends
``opt_j_max``/``opt_j_sum`` and the optimality ratios to campaign records.
"""

from .campaign import REFERENCES_FILE, attach_references, load_references, write_references
from .columns import (RATIO_COLUMNS, REFERENCE_COLUMNS, ROUTE_RATIO_COLUMNS, add_optimal_columns,
                      add_route_gap_columns, reference_table)
from .optimal import (DEFAULT_EXACT_LIMIT, EXACT, HEURISTIC, OBJECTIVES, ReferenceResult,
                      ReferenceSolution, distance_matrices, optimal_references, solve_references)

__all__ = [
    "DEFAULT_EXACT_LIMIT", "EXACT", "HEURISTIC", "OBJECTIVES", "RATIO_COLUMNS", "REFERENCES_FILE",
    "REFERENCE_COLUMNS", "ROUTE_RATIO_COLUMNS", "ReferenceResult", "ReferenceSolution",
    "add_optimal_columns", "add_route_gap_columns", "attach_references", "distance_matrices",
    "load_references", "optimal_references", "reference_table", "solve_references", "write_references",
]
