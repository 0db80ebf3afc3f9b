"""`plc run`: the session (PLC, simulated devices, servers), its start-up probe, stop
signals and report.
"""
