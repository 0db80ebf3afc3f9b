"""Simulation of a project's devices: the capsule machine (drives, ADC, physics twin), the
generic devices and the one entry that picks between them.
"""
