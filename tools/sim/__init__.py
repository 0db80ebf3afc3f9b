"""Wire-level simulators of the machine's devices (CiA 402 drives, Modbus modules)."""
