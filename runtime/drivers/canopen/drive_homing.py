"""A CANopen drive's own homing: the :class:`HomingSequencer` plus its SDO transfers.

The sequencer (:mod:`runtime.drivers.cia402.homing`) decides, one step per cycle; the
transfers it asks for (the homing parameters 0x6098/0x6099/0x609A/0x607C, the mode
0x6060 and its confirmation in 0x6061) run on a helper thread so that the cycle never
waits. On the virtual clock the master joins that thread in ``await_inputs``, so the
answer is there at the next latch whatever the thread's speed (as for the program's SDO
channels).
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable
from contextlib import AbstractContextManager

from canopen.objectdictionary import ObjectDictionary
from canopen.sdo.client import SdoClient
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from runtime.drivers.canopen.object_dictionary import find_variable
from runtime.drivers.cia402.homing import HomingSequencer, HomingSetup, HomingStatus, HomingStep
from runtime.drivers.cia402.objects import Cia402Object

MODE_DISPLAY_READS = 10
"""0x6061 reads after a mode write before the change counts as refused."""

Transfer = Callable[[], AbstractContextManager[None]]
"""The master's exclusive SDO transfer on the drive's link."""


class CanopenDriveHoming:
    """One drive's homing on CANopen.

    Parameters
    ----------
    label
        The drive's name for thread names and messages.
    setup
        The homing parameters.
    cyclic_mode
        The mode the master configured (0x6060 value) and returns to.
    """

    def __init__(self, label: str, setup: HomingSetup, cyclic_mode: int) -> None:
        self.label = label
        self.sequencer = HomingSequencer(setup, cyclic_mode)
        self.mode_shown: int | None = cyclic_mode
        """The mode the drive confirmed after the last change (None: under way)."""
        self.failed = False
        """The last transfer failed (abort, timeout, mode not taken)."""
        self.message = ""
        """Why, when :attr:`failed`."""
        self.thread: threading.Thread | None = None

    @property
    def status(self) -> HomingStatus:
        """The ``homing_status`` to publish."""
        return self.sequencer.status

    @property
    def active(self) -> bool:
        """A procedure is under way: statusword bit 13 means homing error, not
        following error."""
        return self.sequencer.status in (HomingStatus.SWITCHING_MODE,
                                         HomingStatus.IN_PROGRESS)

    def step(self, request: bool, statusword: int | None, operation_enabled: bool,
             sdo: SdoClient | None, od: ObjectDictionary | None,
             transfer: Transfer) -> int:
        """One cycle of the sequencer; starts the transfers it asks for.

        Returns
        -------
        int
            Controlword bits to OR into the Enable operation word (bit 4 or 0).
        """
        busy = self.thread is not None and self.thread.is_alive()
        shown = None if busy else self.mode_shown
        step = self.sequencer.step(request, statusword, operation_enabled, shown,
                                   self.failed and not busy)
        if step.mode is not None:
            self._start(step, sdo, od, transfer)
        return step.control_bits

    def _start(self, step: HomingStep, sdo: SdoClient | None, od: ObjectDictionary | None,
               transfer: Transfer) -> None:
        self.mode_shown = None
        self.failed = False
        self.message = ""
        assert step.mode is not None
        if sdo is None or od is None:
            self.failed, self.message = True, "the node is not configured"
            return
        self.thread = threading.Thread(
            target=self._transfer, args=(step, sdo, od, transfer),
            name=f"canopen-homing-{self.label}", daemon=True)
        self.thread.start()

    def _transfer(self, step: HomingStep, sdo: SdoClient, od: ObjectDictionary,
                  transfer: Transfer) -> None:
        """Helper thread: the parameters (if asked), the mode, its confirmation."""
        assert step.mode is not None
        writes = list(self.sequencer.setup.writes()) if step.write_parameters else []
        writes.append((Cia402Object.MODES_OF_OPERATION, 0, step.mode))
        try:
            with transfer():
                for index, sub, value in writes:
                    sdo.download(index, sub, _encoded(od, index, sub, value))
                display = find_variable(od, Cia402Object.MODES_OF_OPERATION_DISPLAY, 0)
                for _ in range(MODE_DISPLAY_READS):
                    raw = bytes(sdo.upload(Cia402Object.MODES_OF_OPERATION_DISPLAY, 0))
                    shown = display.decode_raw(raw) if display is not None else \
                        int.from_bytes(raw, "little", signed=True)
                    if shown == step.mode:
                        self.mode_shown = step.mode
                        return
        except (SdoAbortedError, SdoCommunicationError, ValueError) as err:
            self.failed, self.message = True, f"{type(err).__name__}: {err}"
            return
        self.failed = True
        self.message = f"the drive does not display mode {step.mode} in 0x6061"

    def join(self, timeout_s: float) -> None:
        """Wait at most ``timeout_s`` for the transfer under way (virtual clock)."""
        if self.thread is not None:
            self.thread.join(max(0.0, timeout_s))


def _encoded(od: ObjectDictionary, index: int, sub: int, value: int) -> bytes:
    var = find_variable(od, index, sub)
    if var is None:
        raise ValueError(f"0x{index:04X}sub{sub} is not in the EDS")
    try:
        return bytes(var.encode_raw(value))
    except (struct.error, TypeError) as err:
        raise ValueError(f"0x{index:04X}sub{sub}: {value} does not fit: {err}") from err
