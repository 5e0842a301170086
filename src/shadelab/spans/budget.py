"""binary:k=auto's default error budget, in degrees of normal angle against exact Phong.

Chosen by `benchmarks/kauto_budget.py` (run: `benchmarks/results/kauto_budget.txt`): the largest of the
budgets tried at which the 8-bit colour error against phong stays <= 1 level on every shared mesh, at every
size and with both tail rules. A module of its own, outside the kernels' cache key (no kernel reads it).
"""
DEFAULT_BUDGET = 0.1
