# Generic CiA 402 drive over Modbus TCP: the objects of device control, cyclic
# synchronous position (CSP) and the profile modes in holding registers (function
# codes 3 and 16). In csp the master writes registers 0..2 and reads 10..14, so one
# cycle is one write of controlword + target position and one read of everything it
# latches; in profile position (pp) the write is 0..2 and 4..9 (the profile), in
# profile velocity (pv) 0..2, 6..9 and 16..17 (the ramps and the target velocity); a
# drive that homes by itself gets 3 (the mode) and 18..26 (the homing objects) too.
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
  profile_velocity:           {address: 4, data_type: uint32, index: 0x6081}
  profile_acceleration:       {address: 6, data_type: uint32, index: 0x6083}
  profile_deceleration:       {address: 8, data_type: uint32, index: 0x6084}
  target_velocity:            {address: 16, data_type: int32, index: 0x60FF}
  homing_method:              {address: 18, data_type: int16, index: 0x6098}
  homing_speed_switch:        {address: 19, data_type: uint32, index: 0x6099}
  homing_speed_zero:          {address: 21, data_type: uint32, index: 0x6099}
  homing_acceleration:        {address: 23, data_type: uint32, index: 0x609A}
  home_offset:                {address: 25, data_type: int32, index: 0x607C}
