"""One node's inputs each cycle: latch its TPDOs, supervise PDOs, heartbeat, EMCY and
malformed frames, publish its variables (a drive's roles through
:mod:`runtime.drivers.cia402.publish`). Cycle thread only."""

from __future__ import annotations

from collections.abc import Callable

from runtime.drivers.canopen.emcy import EmcyMessage, EmcyRecord
from runtime.drivers.canopen.frame_receiver import NodeFrames
from runtime.drivers.canopen.node_link import NodeLink
from runtime.drivers.canopen.settings import MasterSettings
from runtime.drivers.cia402.publish import FAULT_STATES, DriveReading
from runtime.drivers.cia402.state import decode_state
from runtime.faults import Severity
from runtime.process_image import Quality

Report = Callable[[str, str, Severity], None]


class NodeInputs:
    """The input side of a master's cycle, node by node.

    Parameters
    ----------
    config
        The master's settings (TPDO timeout, heartbeat consumer time).
    report
        The master's fault report.
    """

    def __init__(self, config: MasterSettings, report: Report) -> None:
        self.config = config
        self._report = report

    def latch(self, frames: NodeFrames, owed: bool) -> Quality:
        """Latch a node's TPDOs; a missing one counts as missed only when ``owed`` (the
        node has had time to answer the last SYNC, see
        :data:`~runtime.drivers.canopen.master.TPDO_ANSWER_SHARE`)."""
        link = frames.link
        if not link.state.active:
            return Quality.BAD
        awaited = False
        fresh_all = True
        for rx, rx_count, data in frames.tpdos:
            rx.fresh = False
            if rx_count > rx.last_read:
                rx.last_read = rx_count
                rx.values = rx.plan.layout.unpack(data)
                rx.fresh = True
            if rx.plan.awaited:
                awaited = True
                fresh_all = fresh_all and rx.fresh
        if link.drive is not None:
            link.drive.latch([rx.values for rx in link.tpdos],
                             [rx.last_read for rx in link.tpdos])
        if not awaited or fresh_all:
            link.missed = 0
            if link.pdo_lost:
                link.pdo_lost = False
                self._report("pdo_restored", f"{link.label}: TPDOs arrive again",
                             Severity.INFO)
            return Quality.GOOD
        if not owed:
            return Quality.BAD if link.pdo_lost else Quality.STALE
        link.missed += 1
        if link.missed >= self.config.tpdo_timeout_cycles:
            link.pdo_lost = True
            if not link.pdo_reported:
                link.pdo_reported = True
                cobs = ", ".join(f"0x{rx.cob_id:03X}" for rx in link.tpdos
                                 if rx.plan.awaited and not rx.fresh)
                self._report("pdo_timeout",
                             f"{link.label} (node {link.node_id}): no TPDO {cobs} for "
                             f"{link.missed} SYNC cycles", Severity.ERROR)
            return Quality.BAD
        return Quality.STALE

    def supervise_heartbeat(self, link: NodeLink, lost: bool) -> None:
        """Report a lost heartbeat once (until the next acknowledge)."""
        link.hb_lost = lost
        if lost and not link.hb_reported:
            link.hb_reported = True
            self._report("heartbeat_lost",
                         f"{link.label} (node {link.node_id}): no heartbeat for more "
                         f"than {self.config.heartbeat_consumer_ms} ms", Severity.ERROR)

    def supervise_frames(self, link: NodeLink) -> int:
        """Warn once of malformed frames; the number of new ones (bus errors)."""
        m = link.malformed
        total = m.total
        new = total - m.seen_total
        if new == 0:
            return 0
        m.seen_total = total
        if not m.warned:
            m.warned = True
            self._report("malformed_frames",
                         f"{link.label} (node {link.node_id}): malformed or unexpected CAN "
                         f"frames dropped: {m.as_dict()} (counted in the status)",
                         Severity.WARNING)
        return new

    def handle_emcy(self, link: NodeLink, msg: EmcyMessage, now_s: float) -> None:
        """Keep the EMCY in the history, take its error code and report it."""
        link.emcy_history.append(EmcyRecord(now_s, msg))
        if msg.is_reset:
            link.error_code = 0
            self._report("EMCY 0x0000", f"{link.label}: {msg.describe()}", Severity.INFO)
            return
        link.error_code = msg.error_code
        owner = link.drive.sup.owner if link.drive is not None else None
        if owner is None:
            self._report(f"EMCY 0x{msg.error_code:04X}", f"{link.label}: {msg.describe()}",
                         Severity.ERROR)
        else:
            # A drive that faults on it goes to Fault: its axis's ErrorStop.
            self._report(f"EMCY 0x{msg.error_code:04X}", f"{link.label}: {msg.describe()} "
                         f"(drive of axis {owner})", Severity.WARNING)

    def publish(self, link: NodeLink, now_s: float) -> None:
        """The TPDOs' variables with their quality; a drive's role variables."""
        lost = link.comm_lost
        for rx in link.tpdos:
            if not rx.variables:
                continue
            if lost or rx.last_read == 0:
                quality = Quality.BAD
            elif rx.plan.awaited and not rx.fresh:
                quality = Quality.STALE
            else:
                quality = Quality.GOOD
            for slot, var, bit in rx.variables:
                value = rx.values[slot]
                var.set(value if bit is None else bool(int(value) >> bit & 1), quality, now_s)
        drive = link.drive
        if drive is None:
            return
        statusword = drive.statusword
        quality = Quality.BAD if lost else (Quality.GOOD if link.missed == 0 else Quality.STALE)
        if statusword is None:
            quality = Quality.BAD
        faulted = statusword is not None and decode_state(statusword) in FAULT_STATES
        if link.clear_error_on_recovery and statusword is not None and not faulted:
            link.clear_error_on_recovery = False
            link.error_code = 0
        drive.publish(DriveReading(statusword, drive.position, link.error_code, quality,
                                   comm_lost=lost), now_s)
