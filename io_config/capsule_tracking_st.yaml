# The capsule tracking machine with its tracking controller written in Structured
# Text (st_logic/tracking_controller.st) instead of the Python block: the same
# deadband, hysteresis and lead, compiled to Python when the project loads.
#   plc st show io_config/st_logic/tracking_controller.st:TrackingController
extends: capsule_tracking.yaml

project:
  name: capsule-tracking-st

st_sources: [st_logic/*.st]

blocks:
  tracker:
    type: TrackingController
