"""Acyclic SDO from the program: an SdoTransfer block on a CANopen master's SDO channel,
against the simulated drive on the virtual bus; the cycle never waits for the transfer
(on the virtual clock the next latch does, bounded), aborts carry their CiA 301 code."""

from __future__ import annotations

import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from canopen_rig import unique_channel

from io_config.builder import build_plc, make_clock
from runtime.plc import Plc
from tools.run.project_loading import load
from tools.sim.canopen_drive import DEFAULT_EDS, SimulatedCanopenDrives

PROJECT = """\
tasks:
  main: {interval_ms: 10}
devices:
  bus:
    driver: canopen
    channel: CHANNEL
    heartbeat_consumer_ms: 0
    # The abort codes are under test, not the simulator's speed on a loaded host: a
    # missing object's abort must not turn into a client timeout.
    sdo_timeout_ms: 3000
    sdo_channels: [diag]
    drives:
      winch1: {node_id: 1, eds: EDS}
variables:
  go:      {type: BOOL, writable: true}
  write:   {type: BOOL, writable: true}
  index:   {type: UINT, writable: true}
  sub:     {type: USINT, writable: true}
  wvalue:  {type: LINT, writable: true}
  done:    {type: BOOL}
  busy:    {type: BOOL}
  failed:  {type: BOOL}
  abort:   {type: UDINT}
  result:  {type: LINT}
blocks:
  sdo:
    type: function_blocks.fieldbus.sdo_transfer:SdoTransfer
    inputs: {Execute: go, NodeId: 1, Index: index, SubIndex: sub, Write: write,
             WriteValue: wvalue, Ack: bus.diag.ack, ChError: bus.diag.error,
             ChErrorId: bus.diag.error_id, ChResult: bus.diag.result}
    outputs: {Done: done, Busy: busy, Error: failed, ErrorID: abort, Value: result,
              Request: bus.diag.request, ReqNode: bus.diag.node_id,
              ReqIndex: bus.diag.index, ReqSub: bus.diag.subindex,
              ReqWrite: bus.diag.write, ReqValue: bus.diag.value}
"""


@contextmanager
def machine(tmp_path: Path) -> Iterator[tuple[Plc, SimulatedCanopenDrives]]:
    channel = unique_channel("sdo")
    p = tmp_path / "sdo.yaml"
    p.write_text(textwrap.dedent(PROJECT.replace("CHANNEL", channel)
                                 .replace("EDS", str(DEFAULT_EDS))))
    project = load(str(p))
    sim = SimulatedCanopenDrives({"winch1": 1}, channel=channel)
    plc: Plc | None = None
    try:
        sim.start()
        plc = build_plc(project, make_clock(project, virtual=True))
        plc.run(0.03)
        yield plc, sim
    finally:
        if plc is not None:
            plc.close()
        sim.stop()


def transfer(plc: Plc, index: int, sub: int = 0, write: bool = False, value: int = 0
             ) -> dict[str, Any]:
    img = plc.image
    img["index"].set(index)
    img["sub"].set(sub)
    img["write"].set(write)
    img["wvalue"].set(value)
    img["go"].set(True)
    plc.run(0.01)
    busy_at_start = bool(img["busy"].value)
    for _ in range(5):
        plc.run(0.01)
        if not img["busy"].value:
            break
    out = {k: img[k].value for k in ("done", "busy", "failed", "abort", "result")}
    out["busy_at_start"] = busy_at_start
    img["go"].set(False)
    plc.run(0.01)
    assert not img["done"].value and not img["failed"].value  # cleared with Execute
    return out


def test_read_write_and_aborts(tmp_path: Path) -> None:
    with machine(tmp_path) as (plc, sim):
        r = transfer(plc, 0x1000)
        assert r["busy_at_start"] and r["done"] and not r["failed"]
        assert r["result"] == 0x00020192  # the drive's device type
        w = transfer(plc, 0x6065, write=True, value=12345)
        assert w["done"] and not w["failed"]
        assert sim.object_value(1, 0x6065, 0) == 12345
        assert transfer(plc, 0x6065)["result"] == 12345
        missing = transfer(plc, 0x2345)
        assert missing["failed"] and missing["abort"] == 0x06020000
        read_only = transfer(plc, 0x6041, write=True, value=1)
        assert read_only["failed"] and read_only["abort"] == 0x06010002
        sim.model(1).error_code = 0x2310  # what a faulted drive holds in 0x603F
        assert transfer(plc, 0x603F)["result"] == 0x2310
        status = plc.status()["devices"]["bus"]
        assert status["sdo_channels"]["diag"] == {"served": 4, "failed": 2}
        assert plc.state.value == "RUN"
