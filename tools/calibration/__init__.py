"""The self-calibration of the Hall array: the live procedure, its recording and its output."""
