"""The PLC as a Modbus TCP server, at the wire level with pymodbus as the client: every
read function, every write function (FC5/6/15/16) through Plc.write_variable with the
HMI's checks and the cycle-boundary rule, the exception codes, and validate errors."""

from __future__ import annotations

import struct
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pymodbus.client import ModbusTcpClient

from hmi.modbus.server import PlcModbusServer
from io_config.builder import build_plc, make_clock
from runtime.errors import ConfigError
from runtime.plc import Plc
from tools.run.project_loading import load

PROJECT = """\
tasks:
  main: {interval_ms: 10}
variables:
  count:   {type: INT, initial: -5}
  limit:   {type: DINT, initial: 70000, writable: true, min: 0, max: 100000}
  speed:   {type: LREAL, initial: 1.5, writable: true, min: 0.0, max: 10.0}
  running: {type: BOOL, initial: true}
  reset:   {type: BOOL, writable: true}
  mode:    {type: INT, writable: true}
  fixed:   {type: INT, initial: 3}
modbus_server:
  port: 0
  input_registers:
    - {address: 0, variable: count}
  holding_registers:
    - {address: 0, variable: limit, data_type: int32, writable: true}
    - {address: 2, variable: speed, data_type: float32, writable: true}
    - {address: 4, variable: mode, writable: true}
    - {address: 5, variable: fixed}
  coils:
    - {address: 0, variable: reset, writable: true}
  discrete_inputs:
    - {address: 0, variable: running}
"""


def project_file(tmp_path: Path, text: str = PROJECT) -> Path:
    p = tmp_path / "server.yaml"
    p.write_text(textwrap.dedent(text))
    return p


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[Plc, ModbusTcpClient]]:
    project = load(str(project_file(tmp_path)))
    plc = build_plc(project, make_clock(project, virtual=True))
    server = PlcModbusServer(plc, project.section("modbus_server"))
    client = ModbusTcpClient("127.0.0.1", port=0, timeout=2.0)
    try:
        plc.run(0.02)  # a snapshot for the reads
        port = server.start()
        client = ModbusTcpClient("127.0.0.1", port=port, timeout=2.0)
        assert client.connect()  # type: ignore[no-untyped-call]
        yield plc, client
    finally:
        client.close()  # type: ignore[no-untyped-call]
        server.stop()
        plc.close()


def value(plc: Plc, name: str) -> Any:
    return plc.image[name].value


def test_reads_of_every_table(served: tuple[Plc, ModbusTcpClient]) -> None:
    _, c = served
    assert c.read_input_registers(0, count=1, device_id=1).registers == [0xFFFB]  # -5
    regs = c.read_holding_registers(0, count=6, device_id=1).registers
    assert regs[:2] == [0x0001, 0x1170]  # 70000, high word first
    assert struct.unpack(">f", struct.pack(">HH", *regs[2:4]))[0] == 1.5
    assert regs[4:] == [0, 3]
    assert c.read_holding_registers(1, count=1, device_id=1).registers == [0x1170]
    assert c.read_discrete_inputs(0, count=1, device_id=1).bits[0] is True
    assert c.read_coils(0, count=1, device_id=1).bits[0] is False


def test_writes_apply_at_the_next_cycle_boundary(served: tuple[Plc, ModbusTcpClient]) -> None:
    plc, c = served
    assert not c.write_coil(0, True, device_id=1).isError()                      # FC5
    assert not c.write_register(4, 7, device_id=1).isError()                     # FC6
    assert not c.write_coils(0, [False], device_id=1).isError()                  # FC15
    assert not c.write_registers(0, [0x0000, 0x2710], device_id=1).isError()     # FC16
    regs = list(struct.unpack(">HH", struct.pack(">f", 2.25)))
    assert not c.write_registers(2, regs, device_id=1).isError()
    assert value(plc, "mode") == 0 and value(plc, "limit") == 70000  # not yet
    plc.run(0.01)
    assert value(plc, "mode") == 7 and value(plc, "limit") == 10000
    assert value(plc, "speed") == 2.25 and value(plc, "reset") is False


def test_exception_codes(served: tuple[Plc, ModbusTcpClient]) -> None:
    plc, c = served
    over = c.write_registers(0, [0x0002, 0x0000], device_id=1)  # 131072 > max 100000
    assert over.isError() and over.exception_code == 3
    readonly = c.write_register(5, 1, device_id=1)
    assert readonly.isError() and readonly.exception_code == 2
    half = c.write_register(1, 1, device_id=1)  # half of the int32 at 0
    assert half.isError() and half.exception_code == 2
    hole = c.read_holding_registers(5, count=2, device_id=1)  # 6 is no entry
    assert hole.isError() and hole.exception_code == 2
    nan = list(struct.unpack(">HH", struct.pack(">f", 99.0)))  # speed max 10
    refused = c.write_registers(2, nan, device_id=1)
    assert refused.isError() and refused.exception_code == 3
    plc.run(0.01)
    assert value(plc, "limit") == 70000 and value(plc, "speed") == 1.5


def test_validate_names_the_bad_entries(tmp_path: Path) -> None:
    bad = PROJECT.replace("- {address: 5, variable: fixed}",
                          "- {address: 5, variable: fixed, writable: true}\n"
                          "    - {address: 1, variable: mode}\n"
                          "    - {address: 9, variable: nope}")
    bad = bad.replace("- {address: 0, variable: running}",
                      "- {address: 0, variable: count}")
    with pytest.raises(ConfigError) as info:
        load(str(project_file(tmp_path, bad)))
    text = "\n".join(info.value.issues)
    assert "modbus_server.holding_registers[3].writable: 'fixed' is not writable" in text
    assert "modbus_server.holding_registers[4].address: holding_registers 1..1 overlap " \
           "'limit'" in text
    assert "modbus_server.holding_registers[5].variable: unknown variable 'nope'" in text
    assert "modbus_server.discrete_inputs[0].variable: discrete_inputs hold BOOL" in text
    assert all(i.startswith(str(tmp_path / "server.yaml") + ":") for i in info.value.issues)
