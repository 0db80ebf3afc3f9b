"""Settings of the general ``modbus`` driver: schema, and blocks built from them with every
problem named by key path (so that ``plc validate`` reports FILE:LINE:COL)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from runtime.address import Address, Area, parse_address
from runtime.drivers.modbus.data_type import ByteOrder, WordOrder
from runtime.drivers.modbus.point import Point, PointType
from runtime.drivers.modbus.request_block import Function, RequestBlock, WriteMode
from runtime.drivers.modbus.transport import TRANSPORT_FIELDS
from runtime.schema import MapOf, Record, Scalar

Issue = tuple[str, str]

POINT_SCHEMA = Record(
    {
        "at": Scalar("int", minimum=0, maximum=1999,
                     doc="index in the block: bit (coils, inputs) or register"),
        "bit": Scalar("int", minimum=0, maximum=15, doc="bit inside register 'at' (a BOOL)"),
        "data_type": Scalar("str", choices=tuple(t.value for t in PointType),
                            doc="bool (bit blocks, or with 'bit'), int16 .. float64, string"),
        "length": Scalar("int", default=1, minimum=1, maximum=123,
                         doc="registers of a string (two characters each)"),
        "byte_order": Scalar("str", choices=("big", "little"),
                             doc="bytes in a register (default: the device's)"),
        "word_order": Scalar("str", choices=("big", "little"),
                             doc="registers of a 32/64-bit value (default: the device's)"),
        "scale": Scalar("float", default=1.0, doc="value = raw * scale + offset"),
        "offset": Scalar("float", default=0.0, doc="value = raw * scale + offset"),
        "address": Scalar("str", doc="IEC direct address (%IX0.0, %IW4, %QX1.2, %QD8...)"),
        "unit": Scalar("str", default="", doc="unit text"),
        "description": Scalar("str", default="", doc="one line for the HMI"),
    },
    required=("at",),
    doc="one variable of a block",
)

BLOCK_SCHEMA = Record(
    {
        "function": Scalar("str", choices=tuple(f.value for f in Function),
                           doc="read_coils (FC1), read_discrete_inputs (FC2), "
                               "read_holding_registers (FC3), read_input_registers (FC4), "
                               "write_coil (FC5), write_register (FC6), write_coils (FC15), "
                               "write_registers (FC16)"),
        "address": Scalar("int", minimum=0, maximum=65535, doc="first protocol address (0-based)"),
        "count": Scalar("int", minimum=1, maximum=2000, doc="bits or registers"),
        "unit_id": Scalar("int", minimum=0, maximum=255,
                          doc="unit id (default: the device's device_id)"),
        "period_cycles": Scalar("int", default=1, minimum=1, maximum=100_000,
                                doc="exchanged every n cycles of the task"),
        "write": Scalar("str", default="on_change", choices=("on_change", "every_period"),
                        doc="write blocks: when values change, or every period"),
        "points": MapOf(POINT_SCHEMA, min_items=1, doc="variable name -> point"),
    },
    required=("function", "address", "count", "points"),
    doc="one request block",
)

DEVICE_SCHEMA = Record(
    {
        **TRANSPORT_FIELDS,
        "stale_after_ms": Scalar("float", default=100.0, minimum=0.0,
                                 doc="age of a block's last good exchange (ms) beyond which "
                                     "its inputs are BAD"),
        "byte_order": Scalar("str", default="big", choices=("big", "little"),
                             doc="default byte order of the points"),
        "word_order": Scalar("str", default="big", choices=("big", "little"),
                             doc="default word order of the points"),
        "blocks": MapOf(BLOCK_SCHEMA, min_items=1, doc="block name -> request block"),
    },
    required=("blocks",),
    doc="any Modbus TCP/RTU device: request blocks mapped to variables",
)


def _point(device: str, bname: str, block: Mapping[str, Any], function: Function,
           pname: str, raw: Mapping[str, Any], defaults: Mapping[str, Any],
           issues: list[Issue]) -> Point | None:
    key = f"blocks.{bname}.points.{pname}"
    count = int(block["count"])
    at = int(raw["at"])
    bit = raw.get("bit")
    text = raw.get("data_type")
    if function.is_bits:
        if bit is not None:
            issues.append((f"{key}.bit", f"{function.value} carries bits: 'bit' is only for "
                                         "register blocks"))
            return None
        if text not in (None, "bool"):
            issues.append((f"{key}.data_type", f"{function.value} carries bits: expected "
                                               f"bool, found {text!r}"))
            return None
        ptype = PointType.BOOL
    elif bit is not None:
        if text not in (None, "bool"):
            issues.append((f"{key}.data_type", f"a point with 'bit' is a bool, found {text!r}"))
            return None
        ptype = PointType.BOOL
    else:
        ptype = PointType(text or "uint16")
        if ptype is PointType.BOOL:
            issues.append((f"{key}.bit", "a bool in a register block needs 'bit' (0..15)"))
            return None
    point = Point(
        name=f"{device}.{pname}", at=at, point_type=ptype,
        bit=None if bit is None else int(bit),
        length=int(raw.get("length") or 1),
        byte_order=ByteOrder(raw.get("byte_order") or defaults["byte_order"]),
        word_order=WordOrder(raw.get("word_order") or defaults["word_order"]),
        scale=float(raw.get("scale", 1.0)), offset=float(raw.get("offset", 0.0)),
        unit=str(raw.get("unit", "")),
    )
    if point.scale == 0.0:
        issues.append((f"{key}.scale", "expected a non-zero scale"))
        return None
    if at + point.width > count:
        what = "bit" if function.is_bits else "register"
        issues.append((f"{key}.at", f"point needs {what}s {at}..{at + point.width - 1}, "
                                    f"the block has {count} (0..{count - 1})"))
        return None
    if "address" in raw and raw["address"] is not None:
        address = _address(str(raw["address"]), function, point, f"{key}.address", issues)
        if address is None:
            return None
        point = Point(**{**point.__dict__, "address": address})
    return point


def _address(text: str, function: Function, point: Point, key: str,
             issues: list[Issue]) -> Address | None:
    try:
        address = parse_address(text)
    except ValueError as err:
        issues.append((key, str(err)))
        return None
    area = Area.OUTPUT if function.is_write else Area.INPUT
    if address.area is not area:
        issues.append((key, f"expected a %{area.value} address for a {function.value} point, "
                            f"found {text}"))
        return None
    if address.size_bits != point.iec_type.size_bits:
        issues.append((key, f"expected a {point.iec_type.size_bits}-bit address for "
                            f"{point.iec_type.value}, found {text}"))
        return None
    return address


def _overlaps(points: list[tuple[str, Point]], function: Function, bname: str,
              issues: list[Issue]) -> None:
    whole: dict[int, str] = {}      # register (or bit of a bit block) -> point
    bits: dict[tuple[int, int], str] = {}  # (register, bit) -> point
    in_reg: dict[int, str] = {}     # register holding bit points -> a point
    what = "bit" if function.is_bits else "register"
    for pname, p in points:
        if p.bit is not None:
            clash = bits.get((p.at, p.bit)) or whole.get(p.at)
            if clash is None:
                bits[(p.at, p.bit)] = pname
                in_reg.setdefault(p.at, pname)
                continue
            issues.append((f"blocks.{bname}.points.{pname}.bit",
                           f"bit {p.bit} of register {p.at} is already used by point {clash!r}"))
            continue
        cells = range(p.at, p.at + p.width)
        clash = next((whole.get(c) or in_reg.get(c) for c in cells
                      if c in whole or c in in_reg), None)
        if clash is None:
            whole.update({c: pname for c in cells})
            continue
        issues.append((f"blocks.{bname}.points.{pname}.at",
                       f"{what}s {p.at}..{p.at + p.width - 1} overlap point {clash!r}"))


def build_blocks(device: str, settings: Mapping[str, Any]) -> tuple[list[RequestBlock],
                                                                    list[Issue]]:
    """Blocks of a device's resolved settings, and every problem with its key path.

    Checks the quantity limits of each function, points inside their block, bits only
    in bit or register blocks, overlapping points, IEC address area and size, and
    blocks of one unit that read (or write) the same addresses of one table twice.
    """
    issues: list[Issue] = []
    blocks: list[RequestBlock] = []
    names: dict[str, str] = {}
    for bname, raw in (settings.get("blocks") or {}).items():
        key = f"blocks.{bname}"
        function = Function(raw["function"])
        count = int(raw["count"])
        if count > function.max_count:
            issues.append((f"{key}.count", f"{function.value} carries at most "
                                           f"{function.max_count}, found {count}"))
            continue
        address = int(raw["address"])
        if address + count > 65536:
            issues.append((f"{key}.count", f"addresses {address}..{address + count - 1} pass "
                                           "the last address 65535"))
            continue
        points: list[tuple[str, Point]] = []
        for pname, praw in (raw.get("points") or {}).items():
            if pname in names:
                issues.append((f"{key}.points.{pname}", f"point name {pname!r} is already "
                                                        f"used in block {names[pname]!r}"))
                continue
            names[pname] = bname
            p = _point(device, bname, raw, function, pname, praw, settings, issues)
            if p is not None:
                points.append((pname, p))
        _overlaps(points, function, bname, issues)
        unit = raw.get("unit_id")
        blocks.append(RequestBlock(
            name=bname, function=function, address=address, count=count,
            unit_id=int(settings.get("device_id", 1) if unit is None else unit),
            period_cycles=int(raw.get("period_cycles") or 1),
            write_mode=WriteMode(raw.get("write") or "on_change"),
            points=tuple(p for _, p in points),
        ))
    for k, a in enumerate(blocks):
        for b in blocks[:k]:
            if (a.unit_id == b.unit_id and a.function.table == b.function.table
                    and a.function.is_write == b.function.is_write
                    and a.address < b.address + b.count and b.address < a.address + a.count):
                verb = "writes" if a.function.is_write else "reads"
                issues.append((f"blocks.{a.name}.address",
                               f"block {a.name!r} {verb} {a.function.table} "
                               f"{a.address}..{a.address + a.count - 1} of unit {a.unit_id}, "
                               f"overlapping block {b.name!r} "
                               f"({b.address}..{b.address + b.count - 1})"))
    return blocks, issues
