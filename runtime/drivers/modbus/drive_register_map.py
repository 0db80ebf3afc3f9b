"""Where a CiA 402 drive keeps its objects in Modbus holding registers, and its checks.

A map names each CiA 402 object the driver uses, with its register address, data type
and byte/word order. Shipped maps live in ``io_config/register_maps/`` (read by the
project loader, which hands the mapping to the driver); a project may give one inline.

Shape of a map (YAML)::

    name: generic_cia402
    byte_order: big          # defaults for every object
    word_order: big
    objects:
      controlword:      {address: 0, data_type: uint16}
      target_position:  {address: 1, data_type: int32}
      ...
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from runtime.drivers.cia402.objects import Cia402Object
from runtime.drivers.modbus.data_type import ByteOrder, ModbusDataType, WordOrder
from runtime.drivers.modbus.register_codec import decode_registers, encode_values
from runtime.drivers.modbus.register_map import MAX_REGISTERS_PER_READ
from runtime.schema import MapOf, Record, Scalar


class DriveObject(Enum):
    """CiA 402 objects a Modbus drive map may place (value: the key in the map)."""

    CONTROLWORD = "controlword"
    STATUSWORD = "statusword"
    MODES_OF_OPERATION = "modes_of_operation"
    MODES_OF_OPERATION_DISPLAY = "modes_of_operation_display"
    TARGET_POSITION = "target_position"
    POSITION_ACTUAL = "position_actual"
    ERROR_CODE = "error_code"
    PROFILE_VELOCITY = "profile_velocity"
    PROFILE_ACCELERATION = "profile_acceleration"
    PROFILE_DECELERATION = "profile_deceleration"
    TARGET_VELOCITY = "target_velocity"
    HOMING_METHOD = "homing_method"
    HOMING_SPEED_SWITCH = "homing_speed_switch"
    HOMING_SPEED_ZERO = "homing_speed_zero"
    HOMING_ACCELERATION = "homing_acceleration"
    HOME_OFFSET = "home_offset"

    @property
    def index(self) -> int:
        """CiA 402 object index (e.g. 0x6040)."""
        return int(_INDEX[self])

    @property
    def written(self) -> bool:
        """True for objects the master writes."""
        return self in _WRITTEN


_INDEX = {
    DriveObject.CONTROLWORD: Cia402Object.CONTROLWORD,
    DriveObject.STATUSWORD: Cia402Object.STATUSWORD,
    DriveObject.MODES_OF_OPERATION: Cia402Object.MODES_OF_OPERATION,
    DriveObject.MODES_OF_OPERATION_DISPLAY: Cia402Object.MODES_OF_OPERATION_DISPLAY,
    DriveObject.TARGET_POSITION: Cia402Object.TARGET_POSITION,
    DriveObject.POSITION_ACTUAL: Cia402Object.POSITION_ACTUAL,
    DriveObject.ERROR_CODE: Cia402Object.ERROR_CODE,
    DriveObject.PROFILE_VELOCITY: Cia402Object.PROFILE_VELOCITY,
    DriveObject.PROFILE_ACCELERATION: Cia402Object.PROFILE_ACCELERATION,
    DriveObject.PROFILE_DECELERATION: Cia402Object.PROFILE_DECELERATION,
    DriveObject.TARGET_VELOCITY: Cia402Object.TARGET_VELOCITY,
    DriveObject.HOMING_METHOD: Cia402Object.HOMING_METHOD,
    DriveObject.HOMING_SPEED_SWITCH: Cia402Object.HOMING_SPEEDS,
    DriveObject.HOMING_SPEED_ZERO: Cia402Object.HOMING_SPEEDS,
    DriveObject.HOMING_ACCELERATION: Cia402Object.HOMING_ACCELERATION,
    DriveObject.HOME_OFFSET: Cia402Object.HOME_OFFSET,
}
PP_OBJECTS = (DriveObject.PROFILE_VELOCITY, DriveObject.PROFILE_ACCELERATION,
              DriveObject.PROFILE_DECELERATION)
"""Written every cycle in profile position (optional in a map)."""
PV_OBJECTS = (DriveObject.PROFILE_ACCELERATION, DriveObject.PROFILE_DECELERATION,
              DriveObject.TARGET_VELOCITY)
"""Written every cycle in profile velocity (optional in a map)."""
HOMING_PARAMETER_OBJECTS = (DriveObject.HOMING_METHOD, DriveObject.HOMING_SPEED_SWITCH,
                            DriveObject.HOMING_SPEED_ZERO, DriveObject.HOMING_ACCELERATION,
                            DriveObject.HOME_OFFSET)
"""Written every cycle by a drive that homes by itself (optional in a map)."""
_WRITTEN = {DriveObject.CONTROLWORD, DriveObject.MODES_OF_OPERATION, DriveObject.TARGET_POSITION,
            *PP_OBJECTS, *PV_OBJECTS, *HOMING_PARAMETER_OBJECTS}

MANDATORY_OBJECTS = (
    DriveObject.CONTROLWORD,
    DriveObject.STATUSWORD,
    DriveObject.MODES_OF_OPERATION,
    DriveObject.TARGET_POSITION,
    DriveObject.POSITION_ACTUAL,
)
"""Objects a map must place (CiA 402 device control and cyclic synchronous position)."""

_I16 = (ModbusDataType.INT16, ModbusDataType.UINT16)
_INTEGERS = (*_I16, ModbusDataType.INT32, ModbusDataType.UINT32)
ALLOWED_TYPES: dict[DriveObject, tuple[ModbusDataType, ...]] = {
    DriveObject.CONTROLWORD: _I16,
    DriveObject.STATUSWORD: _I16,
    DriveObject.MODES_OF_OPERATION: _I16,
    DriveObject.MODES_OF_OPERATION_DISPLAY: _I16,
    DriveObject.TARGET_POSITION: _INTEGERS,
    DriveObject.POSITION_ACTUAL: _INTEGERS,
    DriveObject.ERROR_CODE: _I16,
    DriveObject.PROFILE_VELOCITY: _INTEGERS,
    DriveObject.PROFILE_ACCELERATION: _INTEGERS,
    DriveObject.PROFILE_DECELERATION: _INTEGERS,
    DriveObject.TARGET_VELOCITY: _INTEGERS,
    DriveObject.HOMING_METHOD: _I16,
    DriveObject.HOMING_SPEED_SWITCH: _INTEGERS,
    DriveObject.HOMING_SPEED_ZERO: _INTEGERS,
    DriveObject.HOMING_ACCELERATION: _INTEGERS,
    DriveObject.HOME_OFFSET: _INTEGERS,
}
"""Data types accepted per object (16-bit words; positions, velocities and
accelerations any integer type)."""

OBJECT_SCHEMA = Record(
    {
        "address": Scalar("int", minimum=0, maximum=65535, doc="holding register (0-based)"),
        "data_type": Scalar("str", doc="int16, uint16, int32, uint32 (see ALLOWED_TYPES)"),
        "byte_order": Scalar("str", choices=("big", "little"), doc="overrides the map's"),
        "word_order": Scalar("str", choices=("big", "little"), doc="overrides the map's"),
        "index": Scalar("any", doc="CiA 402 object index, for documentation"),
    },
    required=("address", "data_type"),
)

REGISTER_MAP_NODE = Record(
    {
        "name": Scalar("str", default="", doc="map name"),
        "description": Scalar("str", default="", doc="what device the map is for"),
        "byte_order": Scalar("str", default="big", choices=("big", "little")),
        "word_order": Scalar("str", default="big", choices=("big", "little")),
        "objects": MapOf(OBJECT_SCHEMA, min_items=1, doc="CiA 402 object -> register"),
    },
    required=("objects",),
    doc="CiA 402 objects in holding registers",
)
"""Schema of an inline map (the checks beyond shape are in :func:`validate_register_map`)."""


def validate_register_map(register_map: Any) -> list[tuple[str, str]]:
    """Every problem of a drive register map, as ``(key_path, message)``.

    Finds unknown keys and objects, unknown data types and orders, data types an
    object cannot have, missing mandatory CiA 402 objects, addresses out of range and
    overlapping registers. The key paths are relative to the map (``objects.
    target_position.data_type``) so the loader can point at the YAML line.

    Parameters
    ----------
    register_map
        The mapping as read from YAML.
    """
    if not isinstance(register_map, Mapping):
        return [("", f"expected a mapping with 'objects', found {register_map!r}")]
    issues = [*_unknown_keys(register_map, REGISTER_MAP_NODE, ""),
              *_order_issues(register_map, "")]
    objects = register_map.get("objects")
    if not isinstance(objects, Mapping):
        issues.append(("objects", f"expected a mapping of CiA 402 objects, found {objects!r}"))
        return issues
    spans: list[_Span] = []
    for name, spec in objects.items():
        object_issues, span = _object_issues(name, spec)
        issues += object_issues
        if span is not None:
            spans.append(span)
    issues += _missing_mandatory_objects(objects)
    issues += _overlapping_registers(spans)
    return issues


_Span = tuple[int, int, str]
"""Registers ``start`` up to (not including) ``end`` taken by the object ``name``."""


def _unknown_keys(mapping: Mapping[Any, Any], node: Record,
                  prefix: str) -> list[tuple[str, str]]:
    """Keys of ``mapping`` that ``node`` does not know; ``prefix`` leads their paths."""
    return [(f"{prefix}{key}", f"unknown key; expected one of {sorted(node.fields)}")
            for key in mapping if key not in node.fields]


def _order_issues(mapping: Mapping[Any, Any], prefix: str) -> list[tuple[str, str]]:
    """Byte and word orders of ``mapping`` (the map's or one object's) that are not
    ``big`` or ``little``."""
    return [(f"{prefix}{key}", f"expected 'big' or 'little', found {mapping[key]!r}")
            for key in ("byte_order", "word_order")
            if key in mapping and mapping[key] not in ("big", "little")]


def _object_issues(name: Any, spec: Any) -> tuple[list[tuple[str, str]], _Span | None]:
    """The problems of one entry of ``objects``, and its registers when its address is
    valid (for the overlap check)."""
    path = f"objects.{name}"
    known = {o.value for o in DriveObject}
    if name not in known:
        return [(path, f"unknown CiA 402 object; expected one of {sorted(known)}")], None
    if not isinstance(spec, Mapping):
        return [(path, f"expected a mapping with address and data_type, found {spec!r}")], None
    issues = [*_unknown_keys(spec, OBJECT_SCHEMA, f"{path}."), *_order_issues(spec, f"{path}.")]
    type_issue, registers = _data_type_issue(DriveObject(name), spec, path)
    if type_issue is not None:
        issues.append(type_issue)
    address: Any = spec.get("address")  # an int once _address_issue finds no problem
    address_issue = _address_issue(address, registers, path)
    if address_issue is not None:
        issues.append(address_issue)
        return issues, None
    return issues, (address, address + registers, name)


def _data_type_issue(obj: DriveObject, spec: Mapping[str, Any],
                     path: str) -> tuple[tuple[str, str] | None, int]:
    """A missing, unknown or disallowed data type of ``obj``, and the registers it
    takes (1 when the type is unknown, so the address is still checked)."""
    dtype_text = spec.get("data_type")
    if dtype_text is None:
        return (f"{path}.data_type", "required key is missing"), 1
    try:
        dtype = ModbusDataType.parse(str(dtype_text))
    except ValueError as err:
        return (f"{path}.data_type", str(err)), 1
    allowed = ALLOWED_TYPES[obj]
    if dtype not in allowed:
        names = ", ".join(t.value for t in allowed)
        return (f"{path}.data_type",
                f"{obj.value} must be one of {names}, found {dtype.value}"), dtype.registers
    return None, dtype.registers


def _address_issue(address: Any, registers: int, path: str) -> tuple[str, str] | None:
    """A missing or non-integer address, or one whose ``registers`` pass the last one."""
    if address is None:
        return (f"{path}.address", "required key is missing")
    if isinstance(address, bool) or not isinstance(address, int):
        return (f"{path}.address", f"expected an integer register address, found {address!r}")
    if not 0 <= address <= 65536 - registers:
        return (f"{path}.address", f"expected 0..{65536 - registers}, found {address}")
    return None


def _missing_mandatory_objects(objects: Mapping[Any, Any]) -> list[tuple[str, str]]:
    """The :data:`MANDATORY_OBJECTS` the map does not place."""
    return [(f"objects.{obj.value}",
             f"mandatory CiA 402 object 0x{obj.index:04X} ({obj.value}) is missing")
            for obj in MANDATORY_OBJECTS if obj.value not in objects]


def _overlapping_registers(spans: list[_Span]) -> list[tuple[str, str]]:
    """Objects whose registers overlap an object placed at a lower address."""
    issues: list[tuple[str, str]] = []
    reach: _Span | None = None  # the span reaching furthest so far
    for b0, b1, n1 in sorted(spans):
        if reach is not None and b0 < reach[1]:
            a0, a1, n0 = reach
            issues.append((f"objects.{n1}.address",
                           f"registers {b0}..{b1 - 1} of {n1} overlap {n0} ({a0}..{a1 - 1})"))
        if reach is None or b1 > reach[1]:
            reach = (b0, b1, n1)
    return issues


@dataclass(frozen=True)
class ObjectSlot:
    """One object's place: address, type and orders."""

    obj: DriveObject
    address: int
    data_type: ModbusDataType
    byte_order: ByteOrder
    word_order: WordOrder

    @property
    def registers(self) -> int:
        """Registers the object occupies."""
        return self.data_type.registers

    def encode(self, value: int) -> np.ndarray:
        """Registers (uint16) holding ``value``."""
        return encode_values(np.array([value]), self.data_type, self.byte_order, self.word_order)

    def decode(self, registers: np.ndarray) -> int:
        """The value held by this object's registers."""
        return int(decode_registers(registers, self.data_type, self.byte_order, self.word_order)[0])


@dataclass(frozen=True)
class RegisterGroup:
    """Objects in consecutive registers, exchanged in one request."""

    address: int
    count: int
    slots: tuple[ObjectSlot, ...]


class DriveRegisterMap:
    """A validated drive map.

    Parameters
    ----------
    register_map
        The mapping (see the module docstring).
    profile
        The profile objects written every cycle besides the target and the
        controlword (:data:`PP_OBJECTS` or :data:`PV_OBJECTS` in a profile mode).

    Raises
    ------
    ValueError
        With every problem ``validate_register_map`` found, one per line, or a
        profile object the map does not place.
    """

    def __init__(self, register_map: Mapping[str, Any],
                 profile: tuple[DriveObject, ...] = ()) -> None:
        issues = validate_register_map(register_map)
        if issues:
            raise ValueError("; ".join(f"{p}: {m}" if p else m for p, m in issues))
        self.name = str(register_map.get("name", ""))
        bo = ByteOrder(register_map.get("byte_order", "big"))
        wo = WordOrder(register_map.get("word_order", "big"))
        self.slots: dict[DriveObject, ObjectSlot] = {}
        for name, spec in register_map["objects"].items():
            obj = DriveObject(name)
            self.slots[obj] = ObjectSlot(
                obj,
                int(spec["address"]),
                ModbusDataType.parse(spec["data_type"]),
                ByteOrder(spec.get("byte_order", bo.value)),
                WordOrder(spec.get("word_order", wo.value)),
            )
        absent = [o.value for o in profile if o not in self.slots]
        if absent:
            raise ValueError(f"objects: the map does not place {', '.join(absent)}, which "
                             "the drive's mode of operation writes")
        cyclic_writes = (DriveObject.TARGET_POSITION, DriveObject.CONTROLWORD, *profile)
        self.write_groups = _groups([self.slots[o] for o in cyclic_writes])
        reads = [s for o, s in self.slots.items() if not o.written]
        self.read_groups = _groups(reads)

    def slot(self, obj: DriveObject) -> ObjectSlot | None:
        """Where ``obj`` is, or None when the map does not place it."""
        return self.slots.get(obj)

    def spans(self) -> list[tuple[int, int]]:
        """``(address, count)`` of every object (for simulators)."""
        return [(s.address, s.registers) for s in self.slots.values()]


def _groups(slots: list[ObjectSlot]) -> list[RegisterGroup]:
    """Merge objects in consecutive registers into requests of at most 123 registers."""
    ordered = sorted(slots, key=lambda s: s.address)
    groups: list[RegisterGroup] = []
    current: list[ObjectSlot] = []
    for slot in ordered:
        if current:
            end = current[-1].address + current[-1].registers
            size = end + slot.registers - current[0].address
            if slot.address != end or size > MAX_REGISTERS_PER_READ - 2:
                groups.append(_group(current))
                current = []
        current.append(slot)
    if current:
        groups.append(_group(current))
    return groups


def _group(slots: list[ObjectSlot]) -> RegisterGroup:
    start = slots[0].address
    end = slots[-1].address + slots[-1].registers
    return RegisterGroup(start, end - start, tuple(slots))
