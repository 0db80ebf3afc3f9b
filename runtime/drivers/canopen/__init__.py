"""CANopen (CiA 301) master for CiA 402 drives, one module per communication service.

Built on python-can for the transport and on ``canopen`` for the EDS parser and the
SDO client; the cyclic PDO/SYNC exchange is done here on raw frames so that it never
blocks.
"""
