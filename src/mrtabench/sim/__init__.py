"""The asynchronous simulator: event kernel, A* planner, robot shell and trial engine."""
