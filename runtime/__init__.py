"""Soft-PLC runtime: process image, clocks, cyclic tasks, lifecycle, drivers, trace.

The runtime runs function blocks and drivers without knowing what they control; it
imports none of ``function_blocks``, ``io_config``, ``hmi`` or ``tools``.
"""
