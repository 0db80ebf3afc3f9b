"""Benchmarks of `plc bench`: one module per group, each beside its baseline measured in
the same run.
"""
