"""``ModbusDrives``: CiA 402 winch drives over Modbus TCP, one connection per drive.

Each drive has the same process-image roles as a CANopen drive
(:mod:`runtime.drivers.cia402.roles`, ``<device>.<drive>.<role>``) and is driven by the
same :class:`~runtime.drivers.cia402.axis.Cia402Axis`. One cycle:

1. ``read_inputs``: take the answer to the exchange sent at the last publish
   (statusword, position actual, error code), latch it; a drive whose answer is
   missing is marked STALE and, after ``fault_after_missed_cycles`` (default 2)
   missed cycles, BAD with one ERROR fault (``modbus_timeout``...).
2. the blocks run.
3. ``write_outputs``: step each axis with the latched statusword and the ``enable``
   output, and send one exchange per drive on its link's worker: one write of
   target position + controlword (one controlword per cycle), then the reads. The
   cycle never waits; on the virtual clock ``await_inputs`` waits (bounded) for the
   answers.

While a drive is not OPERATION_ENABLED the target written is its actual position, so
that enabling never makes it jump. ``enter_safe_state`` quick-stops every drive at
once (a direct controlword write, bounded by ``timeout_ms``) and keeps commanding
quick stop, then disable voltage, until the drive is in SWITCH_ON_DISABLED; to enable
it again, the program's ``enable`` must go False, then True (no restart on a level
left high). ``acknowledge`` sends a fault reset.

Register maps: a mapping (see :mod:`.drive_register_map`); a shipped map name such as
``generic_cia402`` is resolved to its mapping by the project loader with
``io_config.register_map_files.load_register_map`` before the driver is built.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from pymodbus.client.base import ModbusBaseSyncClient

from runtime.drivers.base import Driver, FaultReport
from runtime.drivers.cia402.controlword import Command, controlword
from runtime.drivers.cia402.homing import HomingSetup, HomingStatus
from runtime.drivers.cia402.publish import (
    DriveReading,
    publish_master_state,
    publish_missed,
    publish_reading,
)
from runtime.drivers.cia402.state import Cia402State
from runtime.drivers.modbus.drive_exchange import (
    Exchange,
    exchange,
    profile_values,
    read_groups,
)
from runtime.drivers.modbus.drive_homing import HOMING_OBJECTS, ModbusDriveHoming
from runtime.drivers.modbus.drive_record import ModbusDrive
from runtime.drivers.modbus.drive_register_map import DriveObject, DriveRegisterMap
from runtime.drivers.modbus.drive_settings import (
    MODBUS_DRIVES_SCHEMA,
    MODES_OF_OPERATION,
    PROFILE_WRITES,
    drive_variables,
    drives_of,
    register_map_issues,
)
from runtime.drivers.modbus.link import Failure, ModbusLink, Outcome, checked
from runtime.drivers.modbus.link_health import FAULT_CODES, HealthEvent
from runtime.drivers.modbus.transport import make_client
from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import DriverError
from runtime.faults import Severity
from runtime.process_image import ProcessImage, Quality, Variable


class ModbusDrives(Driver):
    """CiA 402 drives over Modbus TCP (see the module docstring)."""

    kind = "modbus_drives"
    named_files = (("register_map", "register_map"), ("drives.*.register_map", "register_map"))
    settings_schema = MODBUS_DRIVES_SCHEMA

    @classmethod
    def resolved(cls, name: str, settings: Mapping[str, Any]) -> dict[str, Any]:
        """Settings with defaults, checked (raises ``ConfigError`` naming the key)."""
        return resolve_settings(cls.settings_schema, settings, name)

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> list[tuple[str, str]]:
        """Problems of every register map (see
        :func:`~runtime.drivers.modbus.drive_settings.register_map_issues`)."""
        return register_map_issues(settings)

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """The CiA 402 roles of every drive: ``<name>.<drive>.<role>``."""
        return drive_variables(name, settings)

    def __init__(
        self,
        name: str,
        settings: Mapping[str, Any],
        image: ProcessImage,
        report: FaultReport,
    ) -> None:
        resolved = self.resolved(name, settings)
        super().__init__(name, resolved, image, report)
        self.mode = MODES_OF_OPERATION[resolved["mode"]]
        self.profile_objects = PROFILE_WRITES[resolved["mode"]]
        self.fault_after_missed = int(resolved["fault_after_missed_cycles"])
        self.drives: list[ModbusDrive] = drives_of(name, resolved, image)
        self._first_latch = True

    # -- lifecycle ---------------------------------------------------------------

    def open(self) -> None:
        """Connect to every drive, set the mode of operation and latch a first reading.

        Raises
        ------
        DriverError
            Naming the drive and endpoint that cannot be reached or rejects the map.
        """
        try:
            for drive in self.drives:
                self._open_drive(drive)
        except DriverError:
            self.close()
            raise
        self._first_latch = True

    def _open_drive(self, drive: ModbusDrive) -> None:
        if drive.link is not None:
            return
        where = f"{self.name}.{drive.name} ({drive.transport.describe()})"
        link = ModbusLink(make_client(drive.transport), drive.transport.reconnect_ms, where)
        try:
            link.connect_now()
        except DriverError as err:
            link.stop()
            raise DriverError(f"{where}: cannot connect") from err
        link.start()
        drive.link = link
        wait_s = drive.transport.timeout_ms / 1000.0 + 0.5
        mode_regs = drive.reg_map.slots[DriveObject.MODES_OF_OPERATION].encode(self.mode)
        mode_address = drive.reg_map.slots[DriveObject.MODES_OF_OPERATION].address

        def init_job(client: ModbusBaseSyncClient) -> dict[DriveObject, int]:
            device_id = drive.transport.device_id
            rr = client.write_registers(mode_address, mode_regs.tolist(), device_id=device_id)
            checked(rr, f"write modes_of_operation = {self.mode} at {mode_address}")
            return read_groups(client, drive)

        # Boot is not on the cycle: a first request lost to a busy host is tried again.
        for _attempt in range(3):
            outcome = link.run_blocking(init_job, wait_s)
            if outcome.ok:
                break
        if not outcome.ok:
            raise DriverError(f"{where}: first exchange failed: {outcome.message}")
        display = outcome.value.get(DriveObject.MODES_OF_OPERATION_DISPLAY)
        if display is not None and display != self.mode:
            self.report(
                "mode_not_confirmed",
                f"{where}: modes of operation display is {display} after writing {self.mode}",
                Severity.WARNING,
            )
        self._latch(drive, outcome.value, self.now_s)

    def close(self) -> None:
        """Stop every link and close the connections (safe to call twice)."""
        for drive in self.drives:
            link, drive.link = drive.link, None
            drive.pending = False
            if link is not None:
                link.stop()
        self.quality = Quality.BAD

    def safe_state_reached(self) -> bool:
        """Every drive de-energized, or without a link (then nothing more can be sent)."""
        return all(d.link is None or d.axis.de_energized for d in self.drives)

    def enter_safe_state(self) -> None:
        """Quick-stop every drive now (bounded) and keep doing so until it is disabled."""
        waiting: list[ModbusDrive] = []
        word = controlword(Command.QUICK_STOP)
        for drive in self.drives:
            drive.sup.enter_safe_state()
            link = drive.link
            if link is None or drive.axis.state is not Cia402State.OPERATION_ENABLED:
                continue
            if not link.wait_idle(drive.transport.timeout_ms / 1000.0):
                continue
            if drive.pending:
                # Keep the answer owed to the next latch.
                drive.stashed = link.take(0.0)
            slot = drive.reg_map.slots[DriveObject.CONTROLWORD]
            regs = slot.encode(word).tolist()
            device_id = drive.transport.device_id

            def job(
                client: ModbusBaseSyncClient,
                a: int = slot.address,
                r: list[int] = regs,
                d: int = device_id,
            ) -> None:
                checked(client.write_registers(a, r, device_id=d), "write quick stop")

            if link.submit(job):
                waiting.append(drive)
        for drive in waiting:
            assert drive.link is not None
            drive.link.take(drive.transport.timeout_ms / 1000.0)

    def hand_drive_faults_to_axis(self, drive: str, axis: str) -> None:
        """The drive's own faults (its Fault state, statusword bit 13) are the
        ErrorStop of PLCopen axis ``axis``: reported as WARNINGs."""
        found = next((d for d in self.drives if d.name == drive), None)
        if found is None:
            raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")
        found.sup.hand_faults_to_axis(axis)

    def acknowledge(self) -> None:
        """Fault reset on the next publish (rising edge of controlword bit 7)."""
        for drive in self.drives:
            drive.sup.acknowledge()

    # -- cycle -------------------------------------------------------------------

    def read_inputs(self, now_s: float) -> None:
        """Latch each drive's answer to the last exchange; mark missing ones stale."""
        self.now_s = now_s
        self.cycle += 1
        if self._first_latch:
            self._first_latch = False
            for drive in self.drives:
                drive.health.restart(now_s)
        worst = Quality.GOOD
        for drive in self.drives:
            drive.fresh = False
            outcome: Outcome | None = None
            if drive.link is None:
                outcome = Outcome(failure=Failure.DISCONNECTED, message="driver is not open")
            elif drive.stashed is not None:
                outcome, drive.stashed = drive.stashed, None
                drive.pending = False
            elif drive.pending:
                outcome = drive.link.take(0.0)
                drive.pending = False
                if outcome is None:
                    outcome = Outcome(
                        failure=Failure.TIMEOUT,
                        message=f"no answer within the cycle ({drive.transport.timeout_ms} ms)",
                    )
            if outcome is not None:
                self.stats.last_exchange_ms = max(self.stats.last_exchange_ms, outcome.duration_ms)
                if outcome.ok:
                    drive.held_profile = drive.sent_profile
                    self._latch(drive, outcome.value, now_s)
                else:
                    assert outcome.failure is not None
                    self._miss(drive, outcome, now_s)
            status = drive.homing.status if drive.homing is not None else HomingStatus.IDLE
            publish_master_state(drive.roles, status, self._profile_ready(drive), now_s)
            worst = max(worst, drive.health.quality)
        self.quality = worst

    def write_outputs(self, now_s: float) -> None:
        """Step each axis and send its controlword and target (never waits)."""
        self.now_s = now_s
        for drive in self.drives:
            statusword = drive.latched.get(DriveObject.STATUSWORD) if drive.fresh else None
            homing = drive.homing
            if homing is not None:
                # In homing mode statusword bit 13 is a homing error, not a following error.
                drive.axis.csp = not homing.active
            word = drive.sup.step(statusword)
            for event in drive.sup.take_events():
                if event.severity >= Severity.ERROR:
                    drive.roles.fault.set(True, drive.roles.fault.quality, now_s)
                self.report(event.kind.value, event.message, event.severity)
            if homing is not None:
                word = self._step_homing(drive, homing, statusword, word)
            target = drive.sup.target(drive.latched.get(DriveObject.POSITION_ACTUAL, 0))
            if drive.link is None:
                continue
            job = self._cycle_job(drive, word, target)
            if drive.link.submit(job):
                self.stats.writes += 1
            # When the previous exchange is still running, the next latch takes its answer.
            drive.pending = True

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` for every drive's exchange in flight."""
        deadline = time.monotonic() + timeout_s
        ok = True
        for drive in self.drives:
            if drive.link is not None and drive.pending:
                ok = drive.link.wait_idle(max(deadline - time.monotonic(), 0.0)) and ok
        return ok

    def await_inputs(self, timeout_s: float) -> bool:
        """Virtual clock: wait (bounded) until every drive answered the last exchange."""
        deadline = time.monotonic() + timeout_s
        ok = True
        for drive in self.drives:
            if drive.link is not None:
                drive.link.use_virtual_clock(timeout_s)
            if drive.link is not None and drive.pending:
                ok = drive.link.wait_idle(max(deadline - time.monotonic(), 0.0)) and ok
        return ok

    def status(self) -> dict[str, Any]:
        """Kind, quality, counters and, per drive, endpoint, state and quality."""
        out = super().status()
        out["drives"] = {
            d.name: {
                "endpoint": d.transport.describe(),
                "state": d.axis.state.name if d.axis.state else "UNKNOWN",
                "quality": d.health.quality.name,
                "connected": bool(d.link and d.link.connected),
                "last_error": d.health.last_message,
            }
            for d in self.drives
        }
        return out

    # -- internals ---------------------------------------------------------------

    def configure_drive_homing(self, drive: str, setup: HomingSetup) -> None:
        """Drive ``drive`` homes by itself (mode 6) with ``setup`` while its
        ``homing_start`` is TRUE; its cyclic write then carries the mode and the homing
        objects (see :mod:`runtime.drivers.modbus.drive_homing`).

        Raises
        ------
        KeyError
            No such drive, or its register map does not place the homing objects.
        """
        found = next((d for d in self.drives if d.name == drive), None)
        if found is None:
            raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")
        extra = (*self.profile_objects, *HOMING_OBJECTS)
        try:
            found.reg_map = DriveRegisterMap(found.raw_map, extra)
        except ValueError as err:
            raise KeyError(f"{self.name}.{drive}: {err}") from err
        found.homing = ModbusDriveHoming(setup, self.mode)

    def _step_homing(self, drive: ModbusDrive, homing: ModbusDriveHoming,
                     statusword: int | None, word: int) -> int:
        """The homing sequencer's cycle; bit 4 onto the Enable operation word."""
        before = homing.status
        shown = drive.latched.get(DriveObject.MODES_OF_OPERATION_DISPLAY) if drive.fresh \
            else None
        bits = homing.step(bool(drive.roles.homing_start.value), statusword,
                           drive.axis.operation_enabled and drive.fresh, shown)
        if homing.status is HomingStatus.ERROR and before is not HomingStatus.ERROR:
            self.report("drive_homing_error", f"{self.name}.{drive.name}: the drive's homing "
                        f"(method {homing.sequencer.setup.method}) failed", Severity.WARNING)
        return word | bits if word == controlword(Command.ENABLE_OPERATION) else word

    def _profile_ready(self, drive: ModbusDrive) -> bool:
        """The drive answered an exchange that carried what its axis asks now, with
        ramps (and, in pp, the velocity) > 0."""
        mode = self.settings["mode"]
        if mode == "csp" or drive.held_profile is None:
            return False
        asked = tuple(profile_values(drive, self.profile_objects).values())
        positive = 3 if mode == "pp" else 2
        return drive.held_profile == asked and all(v > 0 for v in asked[:positive])

    def _cycle_job(self, drive: ModbusDrive, word: int, target: int) -> Exchange:
        target_slot = drive.reg_map.slots[DriveObject.TARGET_POSITION]
        lo, hi = target_slot.data_type.integer_range
        if not lo <= target <= hi:
            if not drive.clip_reported:
                drive.clip_reported = True
                self.report(
                    "target_out_of_range",
                    f"{self.name}.{drive.name}: target {target} outside the map's "
                    f"{target_slot.data_type.value} range, clipped",
                    Severity.WARNING,
                )
            target = min(max(target, lo), hi)
        values = {DriveObject.CONTROLWORD: word, DriveObject.TARGET_POSITION: target}
        if drive.homing is not None:
            values.update(drive.homing.values())
        profile = profile_values(drive, self.profile_objects)
        values.update(profile)
        drive.sent_profile = tuple(profile.values())
        return exchange(drive, values)

    def _latch(self, drive: ModbusDrive, values: dict[DriveObject, int], stamp_s: float) -> None:
        drive.latched = dict(values)
        drive.fresh = True
        reading = DriveReading(values[DriveObject.STATUSWORD] & 0xFFFF,
                               values[DriveObject.POSITION_ACTUAL],
                               values.get(DriveObject.ERROR_CODE, 0) & 0xFFFF)
        publish_reading(drive.roles, drive.sup, reading, stamp_s)
        self.stats.reads += 1
        if drive.health.good(self.now_s) is HealthEvent.RECOVERED:
            self.report(
                "modbus_recovered",
                f"{self.name}.{drive.name}: {drive.transport.describe()} answers again",
                Severity.INFO,
            )

    def _miss(self, drive: ModbusDrive, outcome: Outcome, now_s: float) -> None:
        assert outcome.failure is not None
        if outcome.failure in (Failure.TIMEOUT, Failure.BUSY):
            self.stats.timeouts += 1
        else:
            self.stats.errors += 1
        event = drive.health.missed(now_s, outcome.failure, outcome.message)
        publish_missed(drive.roles, drive.health.quality, now_s)
        if event is HealthEvent.LOST:
            self.report(
                FAULT_CODES[outcome.failure],
                f"{self.name}.{drive.name}: {drive.transport.describe()} did not answer for "
                f"{drive.health.misses} cycles ({outcome.message})",
                Severity.ERROR,
            )

