"""The communication process: the host in the PLC's process, the child that runs the
servers, the messages between them and the PlcView the servers see there.
"""
