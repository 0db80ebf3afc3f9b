"""The PLC as a Modbus TCP server: chosen variables at register and bit addresses, on a
small MBAP frame server.
"""
