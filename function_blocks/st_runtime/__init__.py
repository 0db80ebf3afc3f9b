"""Run-time support that code compiled from Structured Text calls.

The ST compiler (``io_config/structured_text``) turns each POU into Python source that
uses these helpers for what Python does not do the IEC way: integer wrap-around at a
type's width, truncating division, shifts and rotations, REAL (float32) rounding, the
IEC standard functions. Nothing here does I/O or reads a clock.
"""
