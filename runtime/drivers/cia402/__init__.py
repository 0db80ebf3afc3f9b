"""CiA 402 drive profile logic shared by every bus that carries a CiA 402 drive.

Nothing here imports a bus library: the CANopen master and the Modbus drive driver both
feed latched statuswords in and take controlwords out.
"""
