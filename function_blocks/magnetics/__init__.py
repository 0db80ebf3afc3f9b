"""Magnet field models (dipole, exact cylinder) and the Levenberg-Marquardt pose estimator.

Lengths are in mm, fields in mT and angles in degrees at the block boundary; the
estimator works internally in mm, mT and radians.
"""
