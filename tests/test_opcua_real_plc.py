"""The OPC UA server on the real PLC: the capsule project on the simulated machine.

One PLC runs on the virtual clock for the whole module in a background thread; the
OPC UA server serves it on a free loopback port and asyncua's client browses, reads,
subscribes, writes parameters and calls the methods. Waits are bounded waits for a
state to appear, never timing assertions.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import shutil
import subprocess
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from asyncua import Client, ua
from asyncua.ua.uaerrors import UaStatusCodeError
from machine_rig import cycling_machine
from waiting import wait_for

from hmi.opcua.server import OpcUaServer
from hmi.opcua.settings import OpcUaSettings
from hmi.opcua.users import add_user
from runtime.plc import Plc
from tools.run.project_loading import load

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ROOT / "io_config" / "capsule_tracking.yaml"
URI = "urn:capsule-plc:capsule-tracking"
USER, PASSWORD = "engineer", "pw-for-tests"
WAIT_S = 15.0
ST = ua.StatusCodes

POSE = ("pose.x_mm", "pose.y_mm", "pose.z_mm", "pose.theta_deg", "pose.phi_deg")
TRACKING = ("tracking.magnet_x_mm", "tracking.magnet_y_mm", "tracking.target_x_mm",
            "tracking.active", "axis.ee_x_mm", "axis.ee_y_mm")
DRIVES = tuple(f"drives.winch{i}.{v}" for i in range(1, 5)
               for v in ("position_actual", "statusword", "operation_enabled"))


@dataclass
class Rig:
    plc: Plc
    server: OpcUaServer


def _wait_for(what: str, condition: Callable[[], bool]) -> None:
    wait_for(what, condition, WAIT_S)


async def _eventually(what: str, check: Any) -> None:
    loop = asyncio.get_running_loop()
    deadline = loop.time() + WAIT_S
    while not await check():
        if loop.time() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        await asyncio.sleep(0.02)


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    # The watchdog times real execution even on the virtual clock; on a loaded test host
    # a slow cycle must not put the machine into ERROR.
    project = load(str(PROJECT), ["plc.watchdog_reaction=warn", "tasks.capsule.watchdog_ms=250"])
    users = tmp_path_factory.mktemp("opcua") / "users.yaml"
    add_user(users, USER, PASSWORD)
    with cycling_machine(project, "intestine") as (plc, _):
        _wait_for("the first snapshot", lambda: plc.snapshot()[1] > 0)
        settings = OpcUaSettings.from_settings(
            {"port": 0, "users_file": str(users), "diagnostics_interval_ms": 50.0},
            "capsule-tracking", snapshot_interval_s=0.05)
        server = OpcUaServer(plc, settings)
        server.start()
        try:
            yield Rig(plc, server)
        finally:
            server.stop()


def _client(rig: Rig, user: str | None = None) -> Client:
    client = Client(rig.server.url, timeout=WAIT_S)
    if user is not None:
        client.set_user(user)
        client.set_password(PASSWORD)
    return client


def test_pose_tracking_and_drive_variables_browse_and_read(rig: Rig) -> None:
    async def go() -> None:
        async with _client(rig) as client:
            idx = await client.get_namespace_index(URI)
            plc = await client.nodes.objects.get_child([f"{idx}:capsule-tracking"])
            x = await plc.get_child([f"{idx}:Variables", f"{idx}:pose", f"{idx}:x_mm"])
            assert x.nodeid == ua.NodeId("pose.x_mm", idx)
            winch = await plc.get_child([f"{idx}:Variables", f"{idx}:drives", f"{idx}:winch1",
                                         f"{idx}:position_actual"])
            assert winch.nodeid == ua.NodeId("drives.winch1.position_actual", idx)
            _, _, values = rig.plc.snapshot()
            for name in (*POSE, *TRACKING, *DRIVES):
                dv = await client.get_node(ua.NodeId(name, idx)).read_data_value(
                    raise_on_bad_status=False)
                assert dv.Value.VariantType is not ua.VariantType.Null, name
                assert type(dv.Value.Value) is type(values[name][0]) or isinstance(
                    dv.Value.Value, float), name
                assert dv.SourceTimestamp is not None, name
            bz = client.get_node(ua.NodeId("sensors.bz_mT", idx))
            assert await bz.read_array_dimensions() == [25]
            assert len(await bz.read_value()) == 25
            unit = await (await x.get_child(["0:EngineeringUnits"])).read_value()
            assert unit.DisplayName.Text == "mm"

    asyncio.run(go())


class _Changes:
    def __init__(self) -> None:
        self.values: list[float] = []

    def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
        self.values.append(val)


def test_subscribe_to_the_pose(rig: Rig) -> None:
    async def go() -> None:
        async with _client(rig) as client:
            idx = await client.get_namespace_index(URI)
            handler = _Changes()
            sub = await client.create_subscription(50, handler)
            await sub.subscribe_data_change(client.get_node(ua.NodeId("pose.x_mm", idx)))

            async def moving() -> bool:
                return len(set(handler.values)) >= 5

            await _eventually("five different pose.x_mm values", moving)
            assert all(math.isfinite(v) for v in handler.values)
            await sub.delete()

    asyncio.run(go())


def test_parameter_writes_reach_the_plc(rig: Rig) -> None:
    async def go() -> None:
        d = ua.VariantType
        async with _client(rig, USER) as client:
            idx = await client.get_namespace_index(URI)
            node = client.get_node(ua.NodeId("tracker.deadband_mm", idx))
            await node.write_value(ua.Variant(3.5, d.Double))

            async def applied() -> bool:
                return bool(await node.read_value() == 3.5)

            await _eventually("the new deadband in the snapshots", applied)
            assert rig.plc.snapshot()[2]["tracker.deadband_mm"][0] == 3.5
            refusals = [
                ("tracker.lead_time_s", ua.Variant(2.0, d.Double), ST.BadOutOfRange),
                ("tracker.deadband_mm", ua.Variant(-1.0, d.Double), ST.BadOutOfRange),
                ("lowpass.order", ua.Variant(11, d.Int16), ST.BadOutOfRange),
                ("tracker.deadband_mm", ua.Variant(3, d.Int32), ST.BadTypeMismatch),
                ("pose.x_mm", ua.Variant(1.0, d.Double), ST.BadNotWritable),
            ]
            for name, variant, want in refusals:
                with pytest.raises(UaStatusCodeError) as err:
                    await client.get_node(ua.NodeId(name, idx)).write_value(variant)
                assert err.value.code == want, name
        async with _client(rig) as anonymous:
            with pytest.raises(UaStatusCodeError) as err:
                await anonymous.get_node(ua.NodeId("tracker.deadband_mm", idx)).write_value(
                    ua.Variant(4.0, d.Double))
            assert err.value.code == ST.BadUserAccessDenied
        assert rig.plc.snapshot()[2]["tracker.deadband_mm"][0] == 3.5

    asyncio.run(go())


def test_force_and_release_over_opcua_on_the_real_plc(rig: Rig) -> None:
    async def go() -> None:
        d = ua.VariantType
        async with _client(rig, USER) as client:
            idx = await client.get_namespace_index(URI)
            plc = await client.nodes.objects.get_child([f"{idx}:capsule-tracking"])
            reset = client.get_node(ua.NodeId("cmd.reset_track", idx))
            count = client.get_node(ua.NodeId("Diagnostics/ForcedCount", idx))
            await plc.call_method(f"{idx}:Force", ua.Variant("cmd.reset_track", d.String),
                                  ua.Variant(True, d.Boolean))
            assert rig.plc.force_list()[0]["by"] == f"opcua {USER}"

            async def forced() -> bool:
                dv = await reset.read_data_value(raise_on_bad_status=False)
                return bool(dv.Value.Value is True
                            and dv.StatusCode.value == ST.GoodLocalOverride
                            and await count.read_value() == 1)

            await _eventually("the forced value, GoodLocalOverride", forced)
            with pytest.raises(UaStatusCodeError) as err:
                await plc.call_method(f"{idx}:Force",
                                      ua.Variant("drives.winch1.target_position", d.String),
                                      ua.Variant(0, d.Int32))
            assert err.value.code == ST.BadUserAccessDenied
            await plc.call_method(f"{idx}:Release", ua.Variant("cmd.reset_track", d.String))

            async def released() -> bool:
                dv = await reset.read_data_value(raise_on_bad_status=False)
                return bool(dv.StatusCode.value == ST.Good and await count.read_value() == 0)

            await _eventually("Good again after the release", released)
        events = rig.plc.forces.events()
        assert [(e.action.value, e.by) for e in events[-2:]] == [
            ("force", f"opcua {USER}"), ("release", f"opcua {USER}")]

    asyncio.run(go())


def test_stop_and_start_methods(rig: Rig) -> None:
    async def go() -> None:
        async with _client(rig, USER) as client:
            idx = await client.get_namespace_index(URI)
            plc = await client.nodes.objects.get_child([f"{idx}:capsule-tracking"])
            state = client.get_node(ua.NodeId("Diagnostics/PlcState", idx))
            await plc.call_method(f"{idx}:Stop")

            async def is_state(want: str) -> bool:
                return bool(await state.read_value() == want)

            await _eventually("STOP", lambda: is_state("STOP"))
            await plc.call_method(f"{idx}:Start")
            await _eventually("RUN", lambda: is_state("RUN"))
            cycles = client.get_node(ua.NodeId("Diagnostics/Tasks/capsule/Cycles", idx))
            assert await cycles.read_value() > 0

    asyncio.run(go())


class _Events:
    def __init__(self) -> None:
        self.events: list[Any] = []

    def event_notification(self, event: Any) -> None:
        self.events.append(event)


def test_quick_stop_raises_a_fault_event_and_ack_clears_it(rig: Rig) -> None:
    async def go() -> None:
        async with _client(rig, USER) as client:
            idx = await client.get_namespace_index(URI)
            plc = await client.nodes.objects.get_child([f"{idx}:capsule-tracking"])
            state = client.get_node(ua.NodeId("Diagnostics/PlcState", idx))
            etype = await client.nodes.base_event_type.get_child([f"{idx}:PlcFaultEventType"])
            handler = _Events()
            sub = await client.create_subscription(50, handler)
            await sub.subscribe_events(client.nodes.server, etype)
            await plc.call_method(f"{idx}:QuickStop")

            async def quick_stop_event() -> bool:
                return any(e.FaultCode == "quick_stop" for e in handler.events)

            await _eventually("the quick_stop fault event", quick_stop_event)
            event = next(e for e in handler.events if e.FaultCode == "quick_stop")
            assert (event.FaultSource, event.Severity) == ("operator", 800)
            assert "quick stop by the operator" in event.Message.Text

            async def is_state(want: str) -> bool:
                return bool(await state.read_value() == want)

            await _eventually("ERROR", lambda: is_state("ERROR"))
            with pytest.raises(UaStatusCodeError) as err:
                await plc.call_method(f"{idx}:Start")  # faults not acknowledged yet
            assert err.value.code == ST.BadInvalidState
            await plc.call_method(f"{idx}:Ack")
            await _eventually("STOP after Ack", lambda: is_state("STOP"))
            await plc.call_method(f"{idx}:Start")
            await _eventually("RUN", lambda: is_state("RUN"))
            await sub.delete()

    asyncio.run(go())


NODE_OPCUA = os.environ.get("NODE_OPCUA_MODULES", "")
"""A node_modules folder with node-opcua-client (``npm install node-opcua-client``)."""


@pytest.mark.skipif(not (NODE_OPCUA and shutil.which("node")),
                    reason="set NODE_OPCUA_MODULES to a node_modules with node-opcua-client")
def test_node_opcua_client_interoperates(rig: Rig) -> None:
    script = Path(__file__).with_name("interop") / "node_opcua_check.js"
    done = subprocess.run(["node", str(script), rig.server.url, USER, PASSWORD],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NODE_PATH": NODE_OPCUA})
    assert done.returncode == 0, done.stderr[-2000:]
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("RESULT ")]
    assert lines, done.stdout[-2000:]
    seen = json.loads(lines[-1].removeprefix("RESULT "))
    assert seen["ns"] == rig.server.namespace_index
    assert "1:capsule-tracking" in seen["objects"]
    assert seen["pose_x"][1] == "Good" and math.isfinite(seen["pose_x"][0])
    assert (seen["bz_len"], seen["bz_dims"], seen["eu"]) == (25, [25], "mm")
    assert "BadUserAccessDenied" in seen["anon_write"]
    assert seen["notifications_2s"] >= 2
    assert seen["user_writes"] == {
        "tracker.deadband_mm:Double": "Good", "tracker.deadband_mm:Int32": "BadTypeMismatch",
        "tracker.lead_time_s:Double": "BadOutOfRange", "pose.x_mm:Double": "BadNotWritable"}
    assert (seen["stop_call"], seen["state_after_stop"], seen["start_call"]) == \
        ("Good", "STOP", "Good")
