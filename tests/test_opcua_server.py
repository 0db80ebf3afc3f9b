"""The OPC UA server on a fake PlcView, through asyncua's own client.

Every test starts a server on a free loopback port and talks to it with
``asyncua.Client`` in ``asyncio.run``. Waits are bounded waits for a value or an event
to arrive, never timing assertions.
"""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from asyncua import Client, ua
from asyncua.ua.uaerrors import UaStatusCodeError

from hmi.opcua.server import OpcUaServer, make_opcua_server
from hmi.opcua.settings import OPCUA_SCHEMA, OpcUaSettings, parse_address
from hmi.opcua.users import UserBook, add_user, hash_password, verify_password
from hmi.plc_view import PlcView
from runtime.errors import ConfigError, PlcError
from tests.opcua_fake_view import SCALARS, FakeView

PROJECT = "testcell"
URI = f"urn:capsule-plc:{PROJECT}"
USER, PASSWORD = "operator", "s3cret-pass"
WAIT_S = 10.0
ST = ua.StatusCodes


@pytest.fixture
def users_file(tmp_path: Path) -> Path:
    path = tmp_path / "opcua_users.yaml"
    add_user(path, USER, PASSWORD)
    return path


@pytest.fixture
def view() -> FakeView:
    return FakeView()


@pytest.fixture
def server(view: FakeView, users_file: Path) -> Iterator[OpcUaServer]:
    settings = OpcUaSettings(PROJECT, port=0, users_file=users_file,
                             update_interval_s=0.01, diagnostics_interval_s=0.02)
    with OpcUaServer(view, settings) as srv:
        yield srv


def _client(server: OpcUaServer, user: str | None = None, password: str | None = None
            ) -> Client:
    client = Client(server.url, timeout=WAIT_S)
    if user is not None:
        client.set_user(user)
        client.set_password(password or "")
    return client


def _node(client: Client, idx: int, name: str) -> Any:
    return client.get_node(ua.NodeId(name, idx))


async def _status_of_write(client: Client, idx: int, name: str, variant: ua.Variant) -> int:
    try:
        await _node(client, idx, name).write_value(variant)
    except UaStatusCodeError as err:
        return int(err.code)
    return int(ST.Good)


async def _eventually(what: str, check: Any) -> None:
    """Await ``check()`` until true; fail after WAIT_S (a bound, not a timing check)."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + WAIT_S
    while not await check():
        if loop.time() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        await asyncio.sleep(0.02)


def test_fake_view_satisfies_the_protocol(view: FakeView) -> None:
    assert isinstance(view, PlcView)


def test_browse_the_project_tree(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = await client.get_namespace_index(URI)
            assert idx == server.namespace_index
            plc = await client.nodes.objects.get_child([f"{idx}:{PROJECT}"])
            children = {(await c.read_browse_name()).Name for c in await plc.get_children()}
            assert {"Variables", "Diagnostics", "Start", "Stop", "QuickStop", "Ack"} <= children
            x = await plc.get_child([f"{idx}:Variables", f"{idx}:pose", f"{idx}:x_mm"])
            assert x.nodeid == ua.NodeId("pose.x_mm", idx)
            assert (await x.read_node_class()) is ua.NodeClass.Variable
            # Every variable of the process image, at the string NodeId of its name.
            for name in view.info:
                node = _node(client, idx, name)
                assert (await node.read_browse_name()).Name == name.rsplit(".", 1)[-1]
            assert (await client.get_node(ua.ObjectIds.Server_ServerArray).read_value())[0] == URI

    asyncio.run(go())


def test_read_each_iec_type(server: OpcUaServer) -> None:
    expected_types = {
        "BOOL": ua.VariantType.Boolean, "SINT": ua.VariantType.SByte,
        "INT": ua.VariantType.Int16, "DINT": ua.VariantType.Int32,
        "LINT": ua.VariantType.Int64, "USINT": ua.VariantType.Byte,
        "UINT": ua.VariantType.UInt16, "UDINT": ua.VariantType.UInt32,
        "ULINT": ua.VariantType.UInt64, "BYTE": ua.VariantType.Byte,
        "WORD": ua.VariantType.UInt16, "DWORD": ua.VariantType.UInt32,
        "REAL": ua.VariantType.Float, "LREAL": ua.VariantType.Double,
        "TIME": ua.VariantType.Double, "STRING": ua.VariantType.String,
    }

    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            for name, (iec, value) in SCALARS.items():
                node = _node(client, idx, name)
                dv = await node.read_data_value()
                assert dv.Value.VariantType is expected_types[iec], name
                assert dv.Value.Value == value, name
                assert dv.StatusCode.is_good()
                datatype = await node.read_data_type()
                assert datatype == ua.NodeId(expected_types[iec].value), name
                assert await node.read_value_rank() == ua.ValueRank.Scalar
                assert (await node.read_description()).Text == f"{iec} test variable"
            bz = _node(client, idx, "sensors.bz_mT")
            assert await bz.read_value() == [0.1, 0.2, 0.3, 0.4]
            assert await bz.read_value_rank() == ua.ValueRank.OneDimension
            assert await bz.read_array_dimensions() == [4]
            ok = _node(client, idx, "sensors.ok")
            assert (await ok.read_data_value()).Value.VariantType is ua.VariantType.Boolean
            assert await ok.read_value() == [True, False, True]

    asyncio.run(go())


def test_units_range_quality_and_source_timestamp(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            x = _node(client, idx, "pose.x_mm")
            eu = await (await x.get_child(["0:EngineeringUnits"])).read_value()
            assert eu.DisplayName.Text == "mm"
            assert eu.UnitId == (ord("M") << 16) | (ord("M") << 8) | ord("T")
            rng = await (await x.get_child(["0:EURange"])).read_value()
            assert (rng.Low, rng.High) == (-400.0, 400.0)
            assert (await x.read_description()).Text == "capsule x"
            first = await x.read_data_value(raise_on_bad_status=False)
            view.advance(pose__x_mm=(20.0, 1), io__lreal_v=(float("nan"), 2))

            async def changed() -> bool:
                dv = await x.read_data_value(raise_on_bad_status=False)
                return bool(dv.Value.Value == 20.0)

            await _eventually("the stale value", changed)
            dv = await x.read_data_value(raise_on_bad_status=False)
            assert dv.StatusCode.value == ST.Uncertain
            assert dv.SourceTimestamp > first.SourceTimestamp
            bad = await _node(client, idx, "io.lreal_v").read_data_value(
                raise_on_bad_status=False)
            assert bad.StatusCode.value == ST.Bad
            view.advance(pose__x_mm=(21.0, 0))

            async def good_again() -> bool:
                dv = await x.read_data_value(raise_on_bad_status=False)
                return bool(dv.Value.Value == 21.0 and dv.StatusCode.is_good())

            await _eventually("the good value", good_again)

    asyncio.run(go())


class _Changes:
    def __init__(self) -> None:
        self.values: asyncio.Queue[Any] = asyncio.Queue()

    def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
        self.values.put_nowait(val)


async def _next_matching(queue: asyncio.Queue[Any], want: Any) -> Any:
    async def take() -> Any:
        while True:
            value = await queue.get()
            if value == want:
                return value

    return await asyncio.wait_for(take(), WAIT_S)


def test_subscribe_sees_each_new_snapshot(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            handler = _Changes()
            sub = await client.create_subscription(20, handler)
            await sub.subscribe_data_change(_node(client, idx, "pose.x_mm"))
            assert await _next_matching(handler.values, 12.5) == 12.5  # the initial value
            for value in (30.0, 31.0, -5.5):
                view.advance(pose__x_mm=(value, 0))
                assert await _next_matching(handler.values, value) == value
            await sub.delete()

    asyncio.run(go())


def test_a_value_unlike_its_declaration_is_bad_not_fatal(server: OpcUaServer,
                                                         view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            view.advance(sensors__bz_mT=(1.5, 0), pose__x_mm=(7.0, 0))
            x = _node(client, idx, "pose.x_mm")

            async def copied() -> bool:
                return bool(await x.read_value() == 7.0)

            await _eventually("the next snapshot", copied)
            dv = await _node(client, idx, "sensors.bz_mT").read_data_value(
                raise_on_bad_status=False)
            assert dv.StatusCode.value == ST.BadTypeMismatch

    asyncio.run(go())


def test_diagnostics(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            state = _node(client, idx, "Diagnostics/PlcState")
            assert await state.read_value() == "RUN"
            p99 = _node(client, idx, "Diagnostics/Tasks/fast/ExecP99Ms")
            assert await p99.read_value() == 0.2
            reads = _node(client, idx, "Diagnostics/Devices/adc/Reads")
            assert await reads.read_value() == 7.0
            assert await _node(client, idx, "Diagnostics/Devices/adc/Quality").read_value() \
                == "GOOD"
            view.state = "STOP"

            async def stopped() -> bool:
                return bool(await state.read_value() == "STOP")

            await _eventually("PlcState STOP", stopped)

    asyncio.run(go())


def test_authenticated_writes_are_queued_to_the_plc(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server, USER, PASSWORD) as client:
            idx = server.namespace_index
            d = ua.VariantType
            assert await _status_of_write(client, idx, "tracker.deadband_mm",
                                          ua.Variant(5.0, d.Double)) == ST.Good
            assert await _status_of_write(client, idx, "tracker.gain",
                                          ua.Variant(7, d.Int16)) == ST.Good
            assert await _status_of_write(client, idx, "tracker.enable",
                                          ua.Variant(True, d.Boolean)) == ST.Good
            assert await _status_of_write(client, idx, "tracker.label",
                                          ua.Variant("b", d.String)) == ST.Good
            level = await _node(client, idx, "tracker.gain").read_attribute(
                ua.AttributeIds.UserAccessLevel)
            assert level.Value.Value & (1 << ua.AccessLevel.CurrentWrite.value)
            assert view.pending == [("tracker.deadband_mm", 5.0), ("tracker.gain", 7),
                                    ("tracker.enable", True), ("tracker.label", "b")]
            # Queued, not applied: the node shows the PLC's value until the next snapshot.
            node = _node(client, idx, "tracker.deadband_mm")
            assert await node.read_value() == 2.0
            view.advance()

            async def applied() -> bool:
                return bool(await node.read_value() == 5.0)

            await _eventually("the written value in a snapshot", applied)

    asyncio.run(go())


def test_refused_writes_have_their_status_codes(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        d = ua.VariantType
        async with _client(server, USER, PASSWORD) as client:
            idx = server.namespace_index
            cases = [
                ("tracker.deadband_mm", ua.Variant(5, d.Int32), ST.BadTypeMismatch),
                ("tracker.deadband_mm", ua.Variant("5", d.String), ST.BadTypeMismatch),
                ("tracker.deadband_mm", ua.Variant([1.0], d.Double), ST.BadTypeMismatch),
                ("tracker.deadband_mm", ua.Variant(51.0, d.Double), ST.BadOutOfRange),
                ("tracker.deadband_mm", ua.Variant(-1.0, d.Double), ST.BadOutOfRange),
                ("tracker.gain", ua.Variant(11, d.Int16), ST.BadOutOfRange),
                ("pose.x_mm", ua.Variant(1.0, d.Double), ST.BadNotWritable),
                ("io.bool_in", ua.Variant(False, d.Boolean), ST.BadNotWritable),
                ("Diagnostics/PlcState", ua.Variant("STOP", d.String), ST.BadNotWritable),
                ("pose.x_mm/EURange", ua.Variant(1.0, d.Double), ST.BadNotWritable),
                ("no.such_variable", ua.Variant(1.0, d.Double), ST.BadNodeIdUnknown),
            ]
            for name, variant, want in cases:
                got = await _status_of_write(client, idx, name, variant)
                assert got == want, f"{name} {variant}: {ua.StatusCode(got).name}"
            assert view.pending == []
        async with _client(server) as anonymous:
            got = await _status_of_write(anonymous, idx, "tracker.deadband_mm",
                                         ua.Variant(5.0, d.Double))
            assert got == ST.BadUserAccessDenied
            node = _node(anonymous, idx, "tracker.deadband_mm")
            level = await node.read_attribute(ua.AttributeIds.UserAccessLevel)
            assert level.Value.Value == 1 << ua.AccessLevel.CurrentRead.value
            level = await node.read_attribute(ua.AttributeIds.AccessLevel)
            assert level.Value.Value & (1 << ua.AccessLevel.CurrentWrite.value)
        assert view.pending == []

    asyncio.run(go())


def test_anonymous_batch_write_gets_one_status_per_item(server: OpcUaServer,
                                                        view: FakeView) -> None:
    """Part 4's Write: each WriteValue its own StatusCode, not a service fault."""
    async def go() -> None:
        idx = server.namespace_index
        async with _client(server) as anonymous:
            nodes = [_node(anonymous, idx, n) for n in
                     ("tracker.deadband_mm", "tracker.gain", "pose.x_mm")]
            nodes.append(anonymous.get_node(ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)))
            values = [ua.Variant(5.0, ua.VariantType.Double),
                      ua.Variant(7, ua.VariantType.Int16),
                      ua.Variant(1.0, ua.VariantType.Double),
                      ua.Variant(0, ua.VariantType.Int32)]
            results = await anonymous.write_values(nodes, values,
                                                   raise_on_partial_error=False)
            assert [r.value for r in results] == [ST.BadUserAccessDenied] * 4
        async with _client(server, USER, PASSWORD) as client:
            nodes = [_node(client, idx, n) for n in ("tracker.deadband_mm", "pose.x_mm")]
            results = await client.write_values(
                nodes, [ua.Variant(5.0, ua.VariantType.Double),
                        ua.Variant(1.0, ua.VariantType.Double)],
                raise_on_partial_error=False)
            assert [r.value for r in results] == [ST.Good, ST.BadNotWritable]
        assert view.pending == [("tracker.deadband_mm", 5.0)]

    asyncio.run(go())


def test_forced_values_carry_good_local_override(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        idx = server.namespace_index
        async with _client(server) as client:
            x = _node(client, idx, "pose.x_mm")
            count = _node(client, idx, "Diagnostics/ForcedCount")
            view.forced = ["pose.x_mm"]

            async def forced() -> bool:
                view.advance()
                dv = await x.read_data_value(raise_on_bad_status=False)
                return bool(dv.StatusCode.value == ST.GoodLocalOverride
                            and await count.read_value() == 1)

            await _eventually("GoodLocalOverride on the forced variable", forced)
            other = await _node(client, idx, "tracker.gain").read_data_value()
            assert other.StatusCode.value == ST.Good
            view.forced = []

            async def released() -> bool:
                view.advance()
                dv = await x.read_data_value(raise_on_bad_status=False)
                return bool(dv.StatusCode.value == ST.Good and await count.read_value() == 0)

            await _eventually("Good again after the release", released)

    asyncio.run(go())


def test_force_methods(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        idx = server.namespace_index
        d = ua.VariantType

        async def status(plc: Any, method: str, *args: ua.Variant) -> int:
            try:
                await plc.call_method(f"{idx}:{method}", *args)
            except UaStatusCodeError as err:
                return int(err.code)
            return int(ST.Good)

        async with _client(server, USER, PASSWORD) as client:
            plc = await client.nodes.objects.get_child([f"{idx}:{PROJECT}"])
            name = ua.Variant("pose.x_mm", d.String)
            assert await status(plc, "Force", name, ua.Variant(1.5, d.Double)) == ST.Good
            assert view.force_calls == [("pose.x_mm", 1.5, f"opcua {USER}")]
            cases = [
                (("no.such", ua.Variant(1.0, d.Double)), ST.BadInvalidArgument),
                (("io.bool_in", ua.Variant(5, d.Int32)), ST.BadTypeMismatch),
                (("pose.x_mm", ua.Variant(1e6, d.Double)), ST.BadOutOfRange),
                (("io.dint_v", ua.Variant(1, d.Int32)), ST.BadUserAccessDenied),
            ]
            for (target, value), want in cases:
                got = await status(plc, "Force", ua.Variant(target, d.String), value)
                assert got == want, f"{target}: {ua.StatusCode(got).name}"
            assert await status(plc, "Release", name) == ST.Good
            assert await status(plc, "Release", name) == ST.BadInvalidState
            assert await status(plc, "Force", name, ua.Variant(2.0, d.Double)) == ST.Good
            assert await plc.call_method(f"{idx}:ReleaseAll") == ["pose.x_mm"]
            assert view.forced == []
        calls = len(view.force_calls)
        async with _client(server) as anonymous:
            plc = await anonymous.nodes.objects.get_child([f"{idx}:{PROJECT}"])
            assert await status(plc, "Force", name, ua.Variant(1.0, d.Double)) \
                == ST.BadUserAccessDenied
            assert await status(plc, "ReleaseAll") == ST.BadUserAccessDenied
        assert len(view.force_calls) == calls

    asyncio.run(go())


def test_wrong_password_or_unknown_user_is_refused(server: OpcUaServer) -> None:
    async def go() -> None:
        for user, password in ((USER, "wrong"), ("nobody", PASSWORD)):
            client = _client(server, user, password)
            with pytest.raises(UaStatusCodeError) as err:
                await client.connect()
            assert err.value.code == ST.BadUserAccessDenied
            client.disconnect_socket()

    asyncio.run(go())


def test_methods(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        idx = server.namespace_index
        async with _client(server, USER, PASSWORD) as client:
            plc = await client.nodes.objects.get_child([f"{idx}:{PROJECT}"])
            for method in ("Stop", "Start", "QuickStop", "Ack"):
                assert await plc.call_method(f"{idx}:{method}") is None
            assert view.commands == ["stop", "start", "quick_stop", "ack"]
            view.refuse_commands = True
            with pytest.raises(UaStatusCodeError) as err:
                await plc.call_method(f"{idx}:Start")
            assert err.value.code == ST.BadInvalidState
        async with _client(server) as anonymous:
            plc = await anonymous.nodes.objects.get_child([f"{idx}:{PROJECT}"])
            with pytest.raises(UaStatusCodeError) as err:
                await plc.call_method(f"{idx}:Stop")
            assert err.value.code == ST.BadUserAccessDenied
        assert view.commands == ["stop", "start", "quick_stop", "ack"]

    asyncio.run(go())


class _Events:
    def __init__(self) -> None:
        self.events: asyncio.Queue[Any] = asyncio.Queue()

    def event_notification(self, event: Any) -> None:
        self.events.put_nowait(event)


def test_faults_arrive_as_events(server: OpcUaServer, view: FakeView) -> None:
    async def go() -> None:
        async with _client(server) as client:
            idx = server.namespace_index
            etype = await client.nodes.base_event_type.get_child([f"{idx}:PlcFaultEventType"])
            handler = _Events()
            sub = await client.create_subscription(20, handler)
            await sub.subscribe_events(client.nodes.server, etype)
            view.add_fault("winch2", "drive_fault", "following error")
            event = await asyncio.wait_for(handler.events.get(), WAIT_S)
            assert event.FaultSource == "winch2" and event.FaultCode == "drive_fault"
            assert event.Severity == 800
            assert "following error" in event.Message.Text
            assert event.Cycle == view.cycle
            view.add_fault("adc", "timeout", "no answer")
            event = await asyncio.wait_for(handler.events.get(), WAIT_S)
            assert event.FaultCode == "timeout"  # each fault once: no repeat of the first
            await sub.delete()

    asyncio.run(go())


def test_error_faults_are_alarms_acknowledged_through_the_plc(server: OpcUaServer,
                                                             view: FakeView) -> None:
    async def go() -> None:
        async with _client(server, USER, PASSWORD) as client:
            alarm_type = client.get_node(ua.ObjectIds.AlarmConditionType)
            handler = _Events()
            sub = await client.create_subscription(20, handler)
            await sub.subscribe_events(client.nodes.server, alarm_type)
            view.add_fault("winch3", "drive_fault", "following error")
            raised = await asyncio.wait_for(handler.events.get(), WAIT_S)
            assert raised.ConditionName == "winch3 drive_fault"
            assert raised.Retain is True and raised.Severity == 800
            assert raised.ActiveState.Text == "Active"
            assert raised.AckedState.Text == "Unacknowledged"
            async with _client(server) as late:  # connects after the fault: refresh
                late_events = _Events()
                late_sub = await late.create_subscription(20, late_events)
                await late_sub.subscribe_events(late.nodes.server, alarm_type)
                await late.get_node(ua.ObjectIds.ConditionType).call_method(
                    ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh),
                    ua.Variant(late_sub.subscription_id, ua.VariantType.UInt32))
                retained = await asyncio.wait_for(late_events.events.get(), WAIT_S)
                assert retained.ConditionName == "winch3 drive_fault"
                await late_sub.delete()
            condition = client.get_node(ua.NodeId("Alarms/winch3/drive_fault",
                                                  server.namespace_index))
            await condition.call_method(
                ua.NodeId(ua.ObjectIds.AcknowledgeableConditionType_Acknowledge),
                ua.Variant(raised.EventId, ua.VariantType.ByteString),
                ua.LocalizedText("seen"))
            assert view.commands == ["ack"]
            cleared = await asyncio.wait_for(handler.events.get(), WAIT_S)
            assert cleared.ConditionName == "winch3 drive_fault"
            assert cleared.Retain is False and cleared.AckedState.Text == "Acknowledged"
            with pytest.raises(UaStatusCodeError) as err:
                await condition.call_method(
                    ua.NodeId(ua.ObjectIds.AcknowledgeableConditionType_Acknowledge),
                    ua.Variant(raised.EventId, ua.VariantType.ByteString),
                    ua.LocalizedText("again"))
            assert err.value.code == ST.BadConditionBranchAlreadyAcked
            await sub.delete()

    asyncio.run(go())


def test_client_reconnects_after_a_server_restart(view: FakeView, users_file: Path) -> None:
    settings = OpcUaSettings(PROJECT, port=0, users_file=users_file, update_interval_s=0.01)
    first = OpcUaServer(view, settings)
    first.start()
    port = first.port
    restarted: OpcUaServer | None = None

    async def go() -> None:
        nonlocal restarted
        client = Client(first.url, timeout=2.0)
        await client.connect()
        idx = await client.get_namespace_index(URI)
        assert await _node(client, idx, "pose.x_mm").read_value() == 12.5
        first.stop()
        with pytest.raises((ConnectionError, UaStatusCodeError, TimeoutError)):
            await _node(client, idx, "pose.x_mm").read_value()
        client.disconnect_socket()
        view.advance(pose__x_mm=(42.0, 0))
        restarted = OpcUaServer(view, OpcUaSettings(PROJECT, port=port, users_file=users_file,
                                                    update_interval_s=0.01))
        restarted.start()
        await client.connect()
        idx = await client.get_namespace_index(URI)
        assert await _node(client, idx, "pose.x_mm").read_value() == 42.0
        await client.disconnect()

    try:
        asyncio.run(go())
    finally:
        first.stop()
        if restarted is not None:
            restarted.stop()


def test_server_without_users_file_is_read_only(view: FakeView) -> None:
    with make_opcua_server(view, OpcUaSettings(PROJECT, port=0)) as srv:

        async def go() -> None:
            async with Client(srv.url, timeout=WAIT_S) as client:
                idx = await client.get_namespace_index(URI)
                assert await _node(client, idx, "pose.x_mm").read_value() == 12.5
            client = Client(srv.url, timeout=WAIT_S)
            client.set_user(USER)
            client.set_password(PASSWORD)
            with pytest.raises(UaStatusCodeError):
                await client.connect()
            client.disconnect_socket()

        asyncio.run(go())


def test_port_in_use_is_one_plc_error(server: OpcUaServer, view: FakeView) -> None:
    other = OpcUaServer(view, OpcUaSettings(PROJECT, port=server.port))
    with pytest.raises(PlcError, match="cannot start on"):
        other.start()
    other.stop()


def test_passwords_are_stored_as_salted_hashes(users_file: Path) -> None:
    text = users_file.read_text()
    assert PASSWORD not in text
    book = UserBook.load(users_file)
    assert book.check(USER, PASSWORD)
    assert not book.check(USER, PASSWORD + "x")
    assert not book.check("nobody", PASSWORD)
    assert hash_password(PASSWORD) != hash_password(PASSWORD)  # a new salt every time
    assert verify_password("x", hash_password("x"))
    assert oct(users_file.stat().st_mode & 0o777) == "0o600"
    assert add_user(users_file, USER, "another") is False
    assert UserBook.load(users_file).check(USER, "another")


def test_a_plain_password_in_the_users_file_is_a_config_error(tmp_path: Path) -> None:
    path = tmp_path / "users.yaml"
    path.write_text("users:\n  operator: hunter2\n")
    with pytest.raises(ConfigError, match=r"users\.operator"):
        UserBook.load(path)
    with pytest.raises(ValueError, match="user name"):
        add_user(path, "bad name", "x")


def test_settings_from_settings_and_address() -> None:
    s = OpcUaSettings.from_settings({"port": 4841, "update_interval_ms": 20.0}, "cell")
    assert (s.host, s.port, s.update_interval_s) == ("127.0.0.1", 4841, 0.02)
    assert s.namespace_uri == "urn:capsule-plc:cell"
    s = OpcUaSettings.from_settings({"port": 4841}, "cell", "127.0.0.1:4900")
    assert s.port == 4900
    assert parse_address("[::1]:4840") == ("::1", 4840)
    assert parse_address(":0") == ("127.0.0.1", 0)
    with pytest.raises(ConfigError, match="HOST:PORT"):
        parse_address("localhost:99999")
    s = OpcUaSettings.from_settings({}, "cell", None, 0.02)
    assert (s.update_interval_s, s.snapshot_interval_s) == (0.005, 0.02)
    assert OPCUA_SCHEMA.fields["port"].default == 4840


def test_basic256sha256_with_a_self_signed_certificate(view: FakeView, users_file: Path,
                                                      tmp_path: Path) -> None:
    from asyncua.crypto.cert_gen import setup_self_signed_certificate
    from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
    from cryptography.x509.oid import ExtendedKeyUsageOID

    from hmi.opcua.settings import SecurityMode

    pki = tmp_path / "pki"
    settings = OpcUaSettings(PROJECT, port=0, users_file=users_file, update_interval_s=0.01,
                             security=SecurityMode.BASIC256SHA256_ONLY, pki_dir=pki)
    client_uri = "urn:capsule-plc:test-client"
    client_cert, client_key = tmp_path / "client_cert.der", tmp_path / "client_key.pem"

    async def go(url: str) -> None:
        await setup_self_signed_certificate(client_key, client_cert, client_uri, "localhost",
                                            [ExtendedKeyUsageOID.CLIENT_AUTH], {})
        plain = Client(url, timeout=WAIT_S)
        with pytest.raises(ua.UaError, match="No matching endpoints"):
            await plain.connect()  # no unsecured endpoint
        plain.disconnect_socket()
        for mode in (ua.MessageSecurityMode.SignAndEncrypt, ua.MessageSecurityMode.Sign):
            client = Client(url, timeout=WAIT_S)
            client.application_uri = client_uri
            client.set_user(USER)
            client.set_password(PASSWORD)
            await client.set_security(SecurityPolicyBasic256Sha256, str(client_cert),
                                      str(client_key), mode=mode)
            async with client:
                idx = await client.get_namespace_index(URI)
                assert await _node(client, idx, "pose.x_mm").read_value() == 12.5
                assert await _status_of_write(client, idx, "tracker.gain",
                                              ua.Variant(4, ua.VariantType.Int16)) == ST.Good

    with OpcUaServer(view, settings) as srv:
        asyncio.run(go(srv.url))
    assert view.pending == [("tracker.gain", 4), ("tracker.gain", 4)]
    cert = (pki / "server_cert.der").read_bytes()
    assert oct((pki / "server_key.pem").stat().st_mode & 0o777) == "0o600"
    with OpcUaServer(view, settings):
        pass
    assert (pki / "server_cert.der").read_bytes() == cert  # made once, then reused


def test_with_security_passwords_are_encrypted_on_the_open_endpoint(
    view: FakeView, users_file: Path, tmp_path: Path
) -> None:
    from hmi.opcua.settings import SecurityMode

    settings = OpcUaSettings(PROJECT, port=0, users_file=users_file,
                             security=SecurityMode.BASIC256SHA256, pki_dir=tmp_path / "pki")

    async def go(url: str) -> None:
        client = Client(url, timeout=WAIT_S)
        endpoints = await client.connect_and_get_server_endpoints()
        modes = {(e.SecurityPolicyUri.rsplit("#", 1)[-1], e.SecurityMode) for e in endpoints}
        assert modes == {("None", ua.MessageSecurityMode.None_),
                         ("Basic256Sha256", ua.MessageSecurityMode.Sign),
                         ("Basic256Sha256", ua.MessageSecurityMode.SignAndEncrypt)}
        open_endpoint = next(e for e in endpoints
                             if e.SecurityMode == ua.MessageSecurityMode.None_)
        username = next(t for t in open_endpoint.UserIdentityTokens
                        if t.TokenType == ua.UserTokenType.UserName)
        assert username.SecurityPolicyUri.endswith("#Basic256Sha256")
        client = _client_at(url, USER, PASSWORD)
        async with client:
            idx = await client.get_namespace_index(URI)
            assert await _status_of_write(client, idx, "tracker.gain",
                                          ua.Variant(2, ua.VariantType.Int16)) == ST.Good

    with OpcUaServer(view, settings) as srv:
        asyncio.run(go(srv.url))
    assert view.pending == [("tracker.gain", 2)]


def _client_at(url: str, user: str, password: str) -> Client:
    client = Client(url, timeout=WAIT_S)
    client.set_user(user)
    client.set_password(password)
    return client
