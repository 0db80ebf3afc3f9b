"""An independent reference for the semantics of ST, and the programs of the differential
test (see tests/test_st_differential.py)."""
