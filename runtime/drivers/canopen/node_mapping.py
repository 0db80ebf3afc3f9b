"""A node's PDOs resolved against its EDS: layouts and the process-image variables they carry.

Used by ``plc validate`` (every problem with its key path, no bus), by the driver's
variable declaration, and by the master when it opens. One resolution for all three,
so that what ``validate`` accepts is what ``run`` configures.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from canopen.objectdictionary import ObjectDictionary, ODArray, ODRecord, ODVariable

from runtime.address import Address, Area, parse_address
from runtime.drivers.canopen.eds_types import iec_type_of, type_fits
from runtime.drivers.canopen.object_dictionary import (
    describe,
    find_variable,
    resolve_object,
)
from runtime.drivers.canopen.pdo_mapping import (
    PdoDirection,
    PdoEntry,
    PdoLayout,
    check_pdo_objects,
    layout_of,
    mapped_entry,
)
from runtime.drivers.canopen.settings import (
    DriveSettings,
    ObjectMapping,
    PdoSettings,
    Profile,
)
from runtime.drivers.cia402.objects import Cia402Object
from runtime.errors import DriverError
from runtime.iec_types import IecType
from runtime.process_image import Variable

ROLE_OBJECTS: dict[PdoDirection, tuple[tuple[int, int], ...]] = {
    PdoDirection.RPDO: ((Cia402Object.CONTROLWORD, 0), (Cia402Object.TARGET_POSITION, 0)),
    PdoDirection.TPDO: ((Cia402Object.STATUSWORD, 0), (Cia402Object.POSITION_ACTUAL, 0)),
}
"""Objects a CiA 402 drive's role variables carry (controlword, target, statusword,
position): the master drives them, they get no variable of their own."""

CIA401_DEFAULTS: dict[PdoDirection, tuple[tuple[int, int], ...]] = {
    # (object, maximum entries): 8-bit digital groups, 16-bit analog channels.
    PdoDirection.TPDO: ((0x6000, 8), (0x6401, 4)),
    PdoDirection.RPDO: ((0x6200, 8), (0x6411, 4)),
}
"""CiA 401 default mapping when the YAML gives none: PDO1 the digital channels,
PDO2 the analog ones, as far as the EDS has them."""

SYNC_TYPES = range(1, 241)
"""Transmission types answered on SYNC (1..240: every n-th SYNC)."""

Issue = tuple[str, str]
"""(key path relative to the device, message)."""


@dataclass(frozen=True)
class Binding:
    """One PDO entry bound to a process-image variable.

    Attributes
    ----------
    slot
        Entry position in the PDO's layout.
    variable
        The variable (input for a TPDO, output for an RPDO).
    """

    slot: int
    variable: Variable
    bit: int | None = None
    """For a BOOL taken from (or put into) one bit of the entry; None for the whole."""


@dataclass(frozen=True)
class PdoPlan:
    """One configured PDO: layout, its settings and the variables it carries."""

    layout: PdoLayout
    settings: PdoSettings
    bindings: tuple[Binding, ...]

    @property
    def awaited(self) -> bool:
        """A TPDO answered on every SYNC: the cycle waits for it and times it out."""
        return self.settings.transmission_type == 1


@dataclass(frozen=True)
class NodeMapping:
    """All PDOs of a node."""

    rpdos: tuple[PdoPlan, ...]
    tpdos: tuple[PdoPlan, ...]

    def variables(self) -> list[Variable]:
        """The variables of every binding, TPDOs first."""
        return [b.variable for p in (*self.tpdos, *self.rpdos) for b in p.bindings]

    def find(self, direction: PdoDirection, index: int, subindex: int = 0) -> tuple[int, int]:
        """(PDO position, entry position) of a mapped object, (-1, -1) when absent."""
        plans = self.rpdos if direction is PdoDirection.RPDO else self.tpdos
        for k, plan in enumerate(plans):
            pos = plan.layout.position(index, subindex)
            if pos is not None:
                return k, pos
        return -1, -1


def snake_name(text: str) -> str:
    """An EDS parameter name as a variable name: ``"Velocity actual value"`` ->
    ``velocity_actual_value``."""
    out = re.sub(r"[^0-9A-Za-z]+", "_", text).strip("_").lower()
    if not out or out[0].isdigit():
        out = f"obj_{out}"
    return out


def default_variable_name(var: ODVariable) -> str:
    """Snake-case EDS name; a sub-object is named after its parent and subindex."""
    parent = var.parent
    if isinstance(parent, (ODRecord, ODArray)):
        return f"{snake_name(parent.name)}_{var.subindex}"
    return snake_name(var.name)


def cia401_default_pdos(od: ObjectDictionary, direction: PdoDirection) -> tuple[PdoSettings, ...]:
    """The CiA 401 default PDOs of ``direction`` that the EDS supports (see
    :data:`CIA401_DEFAULTS`)."""
    out: list[PdoSettings] = []
    for index, most in CIA401_DEFAULTS[direction]:
        objects: list[ObjectMapping] = []
        for sub in range(1, most + 1):
            var = find_variable(od, index, sub)
            if var is None or not var.pdo_mappable:
                break
            objects.append(ObjectMapping(f"0x{index:04X}.{sub}"))
        if objects:
            key = "tpdos" if direction is PdoDirection.TPDO else "rpdos"
            out.append(PdoSettings(tuple(objects), key=f"{key}[{len(out)}]"))
    return tuple(out)


class _Addresses:
    """Consecutive IEC addresses from a node's first input/output byte."""

    def __init__(self, area: Area, first_byte: int | None) -> None:
        self.area = area
        self.next_bit = None if first_byte is None else first_byte * 8

    def take(self, iec_type: IecType) -> Address | None:
        if self.next_bit is None:
            return None
        size = iec_type.size_bits
        if size == 1:
            addr = Address(self.area, 1, self.next_bit // 8, self.next_bit % 8)
            self.next_bit += 1
            return addr
        start = -(-self.next_bit // 8) * 8  # whole bytes
        self.next_bit = start + size
        return Address(self.area, size, start // 8)


def _variable(device: str, node: DriveSettings, direction: PdoDirection, label: str,
              entry: PdoEntry, var: ODVariable, spec: ObjectMapping, key: str,
              auto: _Addresses, issues: list[Issue]) -> Variable | None:
    area = Area.INPUT if direction is PdoDirection.TPDO else Area.OUTPUT
    name = spec.variable or default_variable_name(var)
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$", name):
        issues.append((f"{key}.variable", f"expected a variable name of letters, digits and "
                                          f"'_', found {name!r}"))
        return None
    default_type = iec_type_of(entry.data_type)
    if spec.iec_type is not None:
        try:
            iec_type = IecType(spec.iec_type.upper())
        except ValueError:
            names = ", ".join(t.value for t in IecType)
            issues.append((f"{key}.type", f"expected an IEC type ({names}), "
                                          f"found {spec.iec_type!r}"))
            return None
        why = type_fits(iec_type, entry.data_type, entry.size_bits)
        if why is not None:
            issues.append((f"{key}.type", f"{iec_type.value} does not fit "
                                          f"{describe(entry.index, entry.subindex)} "
                                          f"({entry.name}, EDS data type "
                                          f"0x{entry.data_type:04X}): {why}"))
            return None
    elif default_type is None:
        issues.append((key, f"no IEC type holds EDS data type 0x{entry.data_type:04X}"))
        return None
    else:
        iec_type = default_type
    address: Address | None
    if spec.address is not None:
        try:
            address = parse_address(spec.address)
        except ValueError as err:
            issues.append((f"{key}.address", str(err)))
            return None
        if address.area is not area:
            issues.append((f"{key}.address", f"expected a %{area.value} address for a "
                                             f"{direction.value} object, found {spec.address}"))
            return None
        if address.size_bits != iec_type.size_bits:
            issues.append((f"{key}.address", f"expected a {iec_type.size_bits}-bit address "
                                             f"for {iec_type.value}, found {spec.address}"))
            return None
    else:
        address = auto.take(iec_type)
    return Variable(
        name=f"{device}.{node.name}.{name}",
        area=area,
        iec_type=iec_type,
        address=address,
        description=f"{describe(entry.index, entry.subindex)} {entry.name} ({label}, "
                    f"node {node.node_id})",
    )


def _bit_bindings(device: str, node: DriveSettings, direction: PdoDirection, label: str,
                  entry: PdoEntry, spec: ObjectMapping, key: str, slot: int,
                  issues: list[Issue]) -> list[Binding]:
    out: list[Binding] = []
    if entry.is_float:
        issues.append((f"{key}.bits", f"{describe(entry.index, entry.subindex)} is a "
                                      "floating-point object; bits are taken from integers"))
        return out
    area = Area.INPUT if direction is PdoDirection.TPDO else Area.OUTPUT
    for name, bit in spec.bits:
        if bit >= entry.size_bits:
            issues.append((f"{key}.bits.{name}", f"bit {bit} is outside the "
                                                 f"{entry.size_bits}-bit object"))
            continue
        out.append(Binding(slot, Variable(
            name=f"{device}.{node.name}.{name}", area=area, iec_type=IecType.BOOL,
            description=f"{describe(entry.index, entry.subindex)} {entry.name} bit {bit} "
                        f"({label}, node {node.node_id})"), bit))
    return out


def _plan_direction(od: ObjectDictionary, device: str, node: DriveSettings,
                    direction: PdoDirection, pdos: tuple[PdoSettings, ...],
                    issues: list[Issue]) -> list[PdoPlan]:
    plans: list[PdoPlan] = []
    roles = ROLE_OBJECTS[direction] if node.profile is Profile.CIA402 else ()
    first = node.input_address if direction is PdoDirection.TPDO else node.output_address
    auto = _Addresses(Area.INPUT if direction is PdoDirection.TPDO else Area.OUTPUT, first)
    for number, pdo in enumerate(pdos, start=1):
        pkey = f"{node.key}.{pdo.key}"
        label = f"{direction.value}{number}"
        try:
            check_pdo_objects(od, node.node_id, direction, number)
        except DriverError as err:
            issues.append((pkey, str(err)))
            continue
        entries: list[PdoEntry] = []
        specs: list[tuple[PdoEntry, ODVariable, ObjectMapping, str]] = []
        ok = True
        for k, spec in enumerate(pdo.objects):
            okey = f"{pkey}.objects[{k}]" if pdo.key not in ("rpdo", "tpdo") \
                else f"{pkey}[{k}]"
            try:
                entry = mapped_entry(od, node.node_id, direction, number, k + 1, spec.ref)
                var = resolve_object(od, spec.ref, node.node_id)
            except DriverError as err:
                issues.append((okey, str(err)))
                ok = False
                continue
            entries.append(entry)
            specs.append((entry, var, spec, okey))
        if not ok:
            continue
        if direction is PdoDirection.RPDO and pdo.transmission_type not in (
                *SYNC_TYPES, 254, 255):
            issues.append((f"{pkey}.transmission_type",
                           f"expected 1..240, 254 or 255 for an RPDO, found "
                           f"{pdo.transmission_type}"))
            continue
        try:
            layout = layout_of(direction, number, node.node_id, entries, pdo.cob_id)
        except DriverError as err:
            issues.append((f"{pkey}.objects" if pdo.key not in ("rpdo", "tpdo") else pkey,
                           str(err)))
            continue
        bindings = []
        for slot, (entry, var, spec, okey) in enumerate(specs):
            if (entry.index, entry.subindex) in roles:
                if spec.variable is not None:
                    issues.append((f"{okey}.variable",
                                   f"{describe(entry.index, entry.subindex)} is carried by the "
                                   "drive's CiA 402 role variables; it takes no variable"))
                continue
            if spec.bits:
                bindings += _bit_bindings(device, node, direction, label, entry, spec, okey,
                                          slot, issues)
                if spec.variable is None:
                    continue
            v = _variable(device, node, direction, label, entry, var, spec, okey, auto, issues)
            if v is not None:
                bindings.append(Binding(slot, v))
        plans.append(PdoPlan(layout, pdo, tuple(bindings)))
    return plans


def _check_roles(node: DriveSettings, mapping: NodeMapping, issues: list[Issue]) -> None:
    for direction, objects in ROLE_OBJECTS.items():
        plans = mapping.rpdos if direction is PdoDirection.RPDO else mapping.tpdos
        key = "rpdos" if direction is PdoDirection.RPDO else "tpdos"
        for index, sub in objects:
            k, _ = mapping.find(direction, index, sub)
            if k < 0:
                mapped = ", ".join(describe(e.index, e.subindex)
                                   for p in plans for e in p.layout.entries) or "nothing"
                issues.append((f"{node.key}.{key}",
                               f"node {node.node_id}: a CiA 402 drive's {direction.value}s "
                               f"must map {describe(index, sub)}; they map {mapped}"))
            elif direction is PdoDirection.TPDO and not plans[k].awaited:
                issues.append((f"{node.key}.{plans[k].settings.key}.transmission_type",
                               f"node {node.node_id}: {describe(index, sub)} must be in a "
                               "TPDO with transmission_type 1 (every SYNC)"))


def map_node(od: ObjectDictionary, device: str, node: DriveSettings
             ) -> tuple[NodeMapping, list[Issue]]:
    """Resolve every PDO of ``node`` against its EDS.

    Returns
    -------
    mapping, issues
        The PDOs that resolved, and every problem with its key path relative to the
        device (``drives.winch1.tpdos[1].objects[0]``). No issue means the mapping is
        complete.
    """
    issues: list[Issue] = []
    rpdos, tpdos = node.rpdos, node.tpdos
    if node.profile is Profile.CIA401:
        rpdos = rpdos or cia401_default_pdos(od, PdoDirection.RPDO)
        tpdos = tpdos or cia401_default_pdos(od, PdoDirection.TPDO)
    mapping = NodeMapping(
        tuple(_plan_direction(od, device, node, PdoDirection.RPDO, rpdos, issues)),
        tuple(_plan_direction(od, device, node, PdoDirection.TPDO, tpdos, issues)),
    )
    if node.profile is Profile.CIA402 and not issues:
        _check_roles(node, mapping, issues)
    if not mapping.rpdos and not mapping.tpdos and not issues:
        issues.append((node.key, f"node {node.node_id}: no PDO is mapped; give rpdos or "
                                 "tpdos (or a profile with defaults)"))
    return mapping, issues
