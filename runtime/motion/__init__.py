"""PLCopen Motion Control (Part 1) axes over CiA 402 drives.

An axis (:class:`runtime.motion.axis.McAxis`) sits on the process-image variables of
one CiA 402 drive (the shared :mod:`runtime.drivers.cia402` roles, whatever bus
carries it), runs the PLCopen state diagram (:mod:`runtime.motion.state_diagram`) and,
in cyclic synchronous position, generates the set-points itself with a jerk-limited
profile (:mod:`runtime.motion.scurve`). Nothing here talks to a bus.
"""
