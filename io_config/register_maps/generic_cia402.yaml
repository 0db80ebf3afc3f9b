# Generic CiA 402 drive over Modbus TCP: the objects of device control and cyclic
# synchronous position (CSP) in holding registers (function codes 3 and 16).
# The master writes registers 0..3 and reads 10..14, so one cycle is one write of
# controlword + target position and one read of everything it latches.
name: generic_cia402
description: CiA 402 objects in holding registers, 32-bit values most significant word first
byte_order: big
word_order: big
objects:
  controlword:                {address: 0, data_type: uint16, index: 0x6040}
  target_position:            {address: 1, data_type: int32, index: 0x607A}
  modes_of_operation:         {address: 3, data_type: int16, index: 0x6060}
  statusword:                 {address: 10, data_type: uint16, index: 0x6041}
  modes_of_operation_display: {address: 11, data_type: int16, index: 0x6061}
  position_actual:            {address: 12, data_type: int32, index: 0x6064}
  error_code:                 {address: 14, data_type: uint16, index: 0x603F}
