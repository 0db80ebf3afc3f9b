"""The abstract driver: what every fieldbus device looks like to the runtime.

Life of a driver, driven by the PLC:

1. ``__init__(name, settings, image, report)``: keep settings, resolve the process-image
   variables it fills (inputs) and drains (outputs). No I/O yet.
2. ``open()``: connect and configure the device (may block, bounded by the settings'
   timeouts). Called once before the first cycle.
3. Each cycle of the task that owns the device: ``read_inputs(now_s)`` at the start
   (latch what arrived, mark stale what did not; never wait past the configured
   timeout), then the blocks, then ``write_outputs(now_s)``.
   On the virtual clock, ``await_inputs(timeout_s)`` is called before
   ``read_inputs`` so that the answers owed for the previous cycle are in, which
   makes a run reproducible.
4. ``enter_safe_state()`` when the PLC goes to ERROR or STOP; ``acknowledge()`` on
   the operator's ack (fault reset); ``close()`` at the end, always.

Faults are raised through the ``report`` callback, never by an exception out of the
cycle methods: a driver that loses its device marks its inputs BAD, reports, and
keeps returning.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from runtime.drivers.cia402.homing import HomingSetup
from runtime.faults import Fault, Severity
from runtime.process_image import ProcessImage, Quality, Variable
from runtime.schema import Record

FaultReport = Callable[[Fault], None]


@dataclass
class DriverStats:
    """Counters of one driver, readable while running.

    Attributes
    ----------
    reads, writes
        Cycles whose input latch or output publish completed.
    timeouts
        Exchanges that did not complete within the timeout.
    errors
        Protocol or transport errors.
    reconnects
        Successful reconnections after a loss.
    last_exchange_ms
        Real time spent in the last read plus write (ms).
    """

    reads: int = 0
    writes: int = 0
    timeouts: int = 0
    errors: int = 0
    reconnects: int = 0
    last_exchange_ms: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly form."""
        return dict(self.__dict__)


class Driver(ABC):
    """Base class of every fieldbus driver.

    Parameters
    ----------
    name
        Device name from the project.
    settings
        The device's validated settings from YAML (driver-specific keys).
    image
        The process image whose variables the driver fills and drains.
    report
        Callback to raise a fault with the PLC.
    """

    kind: ClassVar[str] = ""
    """Name under which projects select this driver (``driver: canopen``)."""

    settings_schema: ClassVar[Record] = Record({})
    """Shape of the driver's settings in YAML (keys beside ``driver`` and ``task``)."""

    named_files: ClassVar[tuple[tuple[str, str], ...]] = ()
    """Settings that may name a file the project loader reads in before the schema
    check (the runtime reads no YAML): ``(key path, file kind)`` pairs, ``*`` for any
    key of a mapping (``("drives.*.register_map", "register_map")``). The kinds are
    the loader's (``io_config.named_files.FILE_READERS``)."""

    @classmethod
    def declare_variables(cls, name: str, settings: Mapping[str, Any]) -> list[Variable]:
        """Process-image variables this device owns, created before the driver.

        Named ``<device>.<channel>`` (e.g. ``drives.winch1.position_counts``) so that
        function blocks wire to them by name. Called by the project builder and by
        ``plc validate``, so it must not do I/O.
        """
        return []

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> list[tuple[str, str]]:
        """Checks beyond the schema (overlapping registers, missing objects...).

        Returns
        -------
        list of (key path relative to the device, message)
            Empty when the settings are consistent. Called by ``plc validate``; no I/O.
        """
        return []

    def __init__(
        self,
        name: str,
        settings: Mapping[str, Any],
        image: ProcessImage,
        report: FaultReport,
    ) -> None:
        self.name = name
        self.settings = settings
        self.image = image
        self._report = report
        # The project builder declares them first; a driver made on its own (a test,
        # a tool) brings its variables itself.
        for var in self.declare_variables(name, settings):
            if var.name not in image:
                image.add(var)
        self.quality = Quality.BAD
        self.stats = DriverStats()
        self.now_s = 0.0
        self.cycle = 0

    def report(self, code: str, message: str, severity: Severity = Severity.ERROR) -> None:
        """Raise a fault tagged with this device's name and the last cycle time."""
        self._report(Fault(self.name, code, message, severity, self.now_s, self.cycle))

    @abstractmethod
    def open(self) -> None:
        """Connect and configure the device; may block within the configured timeouts.

        Raises
        ------
        DriverError
            When the device cannot be reached or configured.
        """

    @abstractmethod
    def read_inputs(self, now_s: float) -> None:
        """Latch what the device sent into the input variables, with quality and time."""

    @abstractmethod
    def write_outputs(self, now_s: float) -> None:
        """Send the output variables to the device without waiting for an answer."""

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Real clock, simulated devices: wait at most ``timeout_s`` (s) for the answers
        to the last cycle's requests, changing nothing else (timeouts, supervision).

        A simulated device shares the host, and for an in-process one the interpreter,
        with the PLC: where a real device's own processor answers within a millisecond,
        a simulator may not have run yet when the cycle latches. The task gives it this
        bounded wait (see ``Task.answer_wait_s``); for real devices it is never called.

        Returns
        -------
        bool
            False when they did not arrive within ``timeout_s``.
        """
        return True

    def await_inputs(self, timeout_s: float) -> bool:
        """Virtual clock only: wait until the answers owed for the last cycle are in.

        Returns
        -------
        bool
            False when they did not arrive within ``timeout_s`` of real time.
        """
        return True

    def enter_safe_state(self) -> None:
        """Bring the device to its safe state (quick stop, disable, safe outputs)."""
        return None

    def safe_state_reached(self) -> bool:
        """True once the device is in its safe state (drives de-energized).

        The PLC keeps running I/O cycles with safe outputs at shutdown until every
        device says so, within a bound. No I/O here: it answers from the last latch.
        """
        return True

    def acknowledge(self) -> None:
        """Operator acknowledge: reset device faults so it can be enabled again."""
        return None

    def hand_drive_faults_to_axis(self, drive: str, axis: str) -> None:
        """A PLCopen axis owns CiA 402 drive ``drive`` of this device: the faults the
        drive signals itself become that axis's ErrorStop (WARNING faults), not the
        PLC's ERROR (the builder calls this for every axis of the ``axes:`` section).

        Raises
        ------
        KeyError
            The device has no CiA 402 drive ``drive`` (a device without drives has
            none; the ``axes`` check refuses such an axis before).
        """
        raise KeyError(f"{self.name}: no CiA 402 drive {drive!r}")

    def configure_drive_homing(self, drive: str, setup: HomingSetup) -> None:
        """Drive ``drive`` homes by itself (CiA 402 homing mode 6) with ``setup``
        while its ``homing_start`` variable is TRUE (the builder calls this for every
        axis with ``homing: {method: drive}``).

        Raises
        ------
        KeyError
            The device has no CiA 402 drive ``drive``, or its bus does not run drive
            homing (the ``axes`` check refuses such an axis before).
        """
        raise KeyError(f"{self.name}: drive homing is not supported on this device")

    @abstractmethod
    def close(self) -> None:
        """Release the bus or socket; must be safe to call more than once."""

    def status(self) -> dict[str, Any]:
        """JSON-friendly status for the HMI and the report."""
        return {
            "kind": self.kind,
            "quality": self.quality.name,
            "stats": self.stats.as_dict(),
        }
