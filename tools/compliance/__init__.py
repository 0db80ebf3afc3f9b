"""Cycle-time compliance in CI: check-cycle and its budgets, loads, plots, JUnit,
determinism, and the project runs of the pytest plugin.
"""
