"""The profile of a CANopen drive in a profile mode, by SDO: in profile position
0x6081, 0x6083, 0x6084; in profile velocity 0x6083, 0x6084 and the target velocity
0x60FF.

A PLCopen axis in ``mode: pp`` writes the profile of its next set-point (velocity,
acceleration, deceleration, in counts) into the drive's ``profile_*`` variables and
hands the set-point over only once ``profile_ready`` says the drive holds them; in
``mode: pv`` the axis writes the ramps and ``target_velocity``. The
master writes the values that changed on a helper thread (never in the cycle) and
publishes ``profile_ready`` at each latch; on the virtual clock it joins the thread in
``await_inputs``, so the answer is there at the next latch.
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
from runtime.drivers.cia402.objects import PP_OBJECTS

Profile = tuple[int, int, int]
Transfer = Callable[[], AbstractContextManager[None]]


class ProfileWriter:
    """Keeps one drive's profile objects equal to what its axis asks.

    Parameters
    ----------
    label
        The drive's name (thread names).
    objects
        The three objects written, :data:`~runtime.drivers.cia402.objects.PP_OBJECTS` or
        :data:`~runtime.drivers.cia402.objects.PV_OBJECTS`; the first
        ``positive`` of them must be > 0 to be written (a ramp of 0 stops nothing).
    positive
        How many leading objects must be > 0.
    """

    def __init__(self, label: str, objects: tuple[int, int, int] = PP_OBJECTS,
                 positive: int = 3) -> None:
        self.label = label
        self.objects = objects
        self.positive = positive
        self.written: Profile | None = None
        """The values the drive holds (None: not written yet, or a write failed)."""
        self.failed = ""
        """Why the last write failed ("" when it did not)."""
        self.thread: threading.Thread | None = None
        self._writing: Profile | None = None

    def _valid(self, requested: Profile) -> bool:
        return all(v > 0 for v in requested[:self.positive])

    def ready(self, requested: Profile) -> bool:
        """The drive holds ``requested`` (valid) and no write is under way."""
        busy = self.thread is not None and self.thread.is_alive()
        return not busy and self._valid(requested) and self.written == requested

    def step(self, requested: Profile, sdo: SdoClient | None, od: ObjectDictionary | None,
             transfer: Transfer) -> None:
        """Start writing ``requested`` when it differs from what the drive holds."""
        busy = self.thread is not None and self.thread.is_alive()
        if busy or sdo is None or od is None or not self._valid(requested):
            return
        if requested == self.written or (requested == self._writing and self.failed):
            return  # held already, or refused once: the axis times out on it
        self._writing = requested
        self.thread = threading.Thread(target=self._write, args=(requested, sdo, od, transfer),
                                       name=f"canopen-profile-{self.label}", daemon=True)
        self.thread.start()

    def _write(self, values: Profile, sdo: SdoClient, od: ObjectDictionary,
               transfer: Transfer) -> None:
        """Helper thread: only the objects whose value changed."""
        old = self.written
        self.written = None
        try:
            with transfer():
                for k, (index, value) in enumerate(zip(self.objects, values, strict=True)):
                    if old is not None and old[k] == value:
                        continue
                    var = find_variable(od, index, 0)
                    if var is None:
                        raise ValueError(f"0x{index:04X} is not in the EDS")
                    sdo.download(index, 0, bytes(var.encode_raw(value)))
        except (SdoAbortedError, SdoCommunicationError, ValueError, struct.error) as err:
            self.failed = f"{type(err).__name__}: {err}"
            return
        self.failed = ""
        self.written = values

    def join(self, timeout_s: float) -> None:
        """Wait at most ``timeout_s`` for the write under way (virtual clock)."""
        if self.thread is not None:
            self.thread.join(max(0.0, timeout_s))
