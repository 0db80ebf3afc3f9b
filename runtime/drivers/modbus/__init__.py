"""Modbus drivers on pymodbus: the analog-input module and CiA 402 drives over Modbus TCP.

Layers, one per file: ``data_type`` (register data types and byte/word orders),
``register_codec`` (vectorized register <-> value conversion), ``register_map`` (the
analog-input block and its scaling), ``settings`` (defaults and checks from the
schema), ``transport`` (TCP / RTU client setup), ``link`` (the worker thread that owns
a client, bounded timeouts, background reconnection), ``link_health`` (stale / bad
tracking and fault reporting), ``analog_input`` and ``drive`` (the drivers).
"""
