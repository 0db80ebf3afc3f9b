"""Planar four-cable robot (CDPR): geometry, kinematics, workspace, motion profile and axis.

Corner order used everywhere (drives, cables, arrays of shape (4, ...)): counter-clockwise
from the bottom-left corner seen from above, i.e. 0 = (-x, -y), 1 = (+x, -y),
2 = (+x, +y), 3 = (-x, +y) for a frame centred on the origin.
"""
