"""The schema of a project file's top-level sections.

Device settings beyond ``driver`` and ``task`` are checked against the selected
driver's own ``settings_schema``; block parameters against the block's declared
ports. Sections owned by other layers (``simulation``, ``hmi``) are checked against
schemas those layers pass in.
"""

from __future__ import annotations

from typing import Any

from io_config.limits import LIMITS
from runtime.schema import AnyOf, ListOf, MapOf, Record, Scalar

NAME_DOC = "letters, digits, '_' and '.'"

BUDGETS = Record(
    {
        "exec_p50_ms": Scalar("float", minimum=0.0, doc="median execution time limit"),
        "exec_p99_ms": Scalar("float", minimum=0.0, doc="99th percentile execution time"),
        "exec_max_ms": Scalar("float", minimum=0.0, doc="worst execution time"),
        "lateness_p99_ms": Scalar("float", minimum=0.0, doc="99th percentile start lateness"),
        "lateness_max_ms": Scalar("float", minimum=0.0, doc="worst start lateness"),
        "overruns": Scalar("int", minimum=0, doc="watchdog overruns allowed"),
        "jitter_p99_ms": Scalar("float", minimum=0.0,
                                doc="99th percentile start-to-start deviation"),
        "watchdog_trips": Scalar("int", minimum=0, doc="watchdog trips allowed"),
    }
)

TASK = Record(
    {
        "interval_ms": Scalar("float", 10.0, minimum=0.001, maximum=60_000.0),
        "priority": Scalar("int", 10, minimum=0, maximum=255),
        "watchdog_ms": Scalar("float", minimum=0.001),
        "watchdog_sensitivity": Scalar("int", 3, minimum=1, maximum=1000),
        "budgets": BUDGETS,
        "blocks": ListOf(Scalar("str"), doc="block instances in execution order"),
        "description": Scalar("str"),
    }
)

VARIABLE = Record(
    {
        "type": Scalar("str", doc="IEC type: LREAL, DINT, BOOL, ... or ARRAY[0..24] OF LREAL"),
        "area": Scalar("str", "memory", choices=("input", "output", "memory")),
        "address": Scalar("str", doc="IEC direct address, e.g. %IW10"),
        "initial": Scalar("any"),
        "safe_value": Scalar("any"),
        "unit": Scalar("str"),
        "min": Scalar("float"),
        "max": Scalar("float"),
        "writable": Scalar("bool", False),
        "retain": Scalar("bool", False, doc="survives stop, kill and power cut"),
        "force": Scalar("str", choices=("allowed",),
                        doc="forcing permitted on a drive's controlword or target; an "
                            "entry of only 'force' (and 'description') names a variable "
                            "a device declares"),
        "description": Scalar("str"),
    },
)
"""A variable; ``type`` is required except in an entry that only annotates a device's
variable with ``force`` (checked by :mod:`io_config.checks.force_annotations`)."""

BLOCK = Record(
    {
        "type": Scalar("str", doc="standard name (TON, ...), package.module:ClassName, "
                                  "st:FILE.st:FB_NAME or a FUNCTION_BLOCK of st_sources"),
        "task": Scalar("str"),
        "params": MapOf(Scalar("any")),
        "params_file": AnyOf((Scalar("path"), ListOf(Scalar("path"), min_items=1)),
                             doc="YAML file(s) of extra parameters (baseline, calibration); "
                                 "later files win"),
        "inputs": MapOf(Scalar("any")),
        "outputs": MapOf(Scalar("any")),
        "description": Scalar("str"),
    },
    required=("type",),
)

TRACE = Record(
    {
        "path": Scalar("str", doc="CSV file to write (the --trace option overrides it)"),
        "task": Scalar("str"),
        "variables": ListOf(Scalar("str"), min_items=1),
        "every_cycles": Scalar("int", 1, minimum=1),
    }
)

REALTIME = Record(
    {
        "sched_fifo": Scalar("bool", True),
        "priority": Scalar("int", 50, minimum=1, maximum=99),
        "lock_memory": Scalar("bool", False),
        "gc_freeze": Scalar("bool", True),
        "spin_us": Scalar("float", 200.0, minimum=0.0, maximum=5000.0),
        "switch_interval_ms": Scalar("float", 0.5, minimum=0.0, maximum=100.0),
    }
)

RETAIN = Record(
    {
        "file": Scalar("str", doc="retain file; its two slots are FILE.0 and FILE.1"),
        "interval_ms": Scalar("float", 1000.0, minimum=1.0, maximum=3_600_000.0,
                              doc="least PLC time between two writes"),
        "parameters": ListOf(Scalar("str"), doc="block parameters retained, block.param"),
        "virtual_clock": Scalar("bool", False,
                                doc="also restore and save on the virtual clock (off: a "
                                    "simulated run is reproducible, a fresh machine)"),
    }
)

PLC = Record(
    {
        "base_tick_ms": Scalar("float", 1.0, minimum=0.001, maximum=1000.0),
        "watchdog_reaction": Scalar("str", "warn", choices=("warn", "stop", "safe_state")),
        "autostart": Scalar("bool", True),
        "snapshot_interval_ms": Scalar("float", 50.0, minimum=1.0),
        "realtime": REALTIME,
        "retain": RETAIN,
        "limits": LIMITS,
    }
)

AXIS_LIMITS = Record(
    {
        "velocity": Scalar("float", doc="largest velocity, units/s (> 0)"),
        "acceleration": Scalar("float", doc="largest acceleration, units/s^2 (> 0)"),
        "deceleration": Scalar("float", doc="largest deceleration, units/s^2 (> 0; "
                                            "default: the acceleration)"),
        "jerk": Scalar("float", doc="largest jerk, units/s^3 (> 0)"),
        "position_min": Scalar("float", doc="software position limit, units (default: none)"),
        "position_max": Scalar("float", doc="software position limit, units (default: none)"),
    },
    required=("velocity", "acceleration", "jerk"),
)

AXIS_HOMING = Record(
    {
        "method": Scalar("str", "set_position", choices=("set_position", "drive"),
                         doc="set_position: MC_Home sets the position where the axis "
                             "stands; drive: the drive's own homing, CiA 402 homing "
                             "mode 6 (CANopen drives)"),
        "drive_method": Scalar("int", 37, minimum=-128, maximum=127,
                               doc="drive: 0x6098 homing method (19/20 home switch, "
                                   "37 present position, ...)"),
        "switch_speed": Scalar("float", 10.0,
                               doc="drive: 0x6099.1 speed searching the switch, units/s"),
        "zero_speed": Scalar("float", 1.0,
                             doc="drive: 0x6099.2 speed searching the edge, units/s"),
        "acceleration": Scalar("float", 100.0,
                               doc="drive: 0x609A homing acceleration, units/s^2"),
        "offset": Scalar("float", 0.0,
                         doc="drive: 0x607C home offset, the drive's position at the "
                             "home, units"),
    }
)

AXIS = Record(
    {
        "drive": Scalar("str", doc="the CiA 402 drive, <device>.<drive>"),
        "counts_per_unit": Scalar("float", doc="drive counts per axis unit (not 0; "
                                               "negative reverses)"),
        "unit": Scalar("str", "unit", doc="name of the unit (mm, deg, ...)"),
        "mode": Scalar("str", "csp", choices=("csp", "pp", "pv"),
                       doc="csp: the PLC sends a set-point every cycle; pp: the drive's "
                           "profile position runs each move; pv: the drive's profile "
                           "velocity (velocity moves, halt, stop); pp and pv on CANopen "
                           "drives in the same mode"),
        "limits": AXIS_LIMITS,
        "following_error_window": Scalar("float", 0.0, minimum=0.0,
                                         doc="largest |set-point - actual|, units "
                                             "(0: only the drive's own check)"),
        "feedback_delay_cycles": Scalar("int", 1, minimum=1, maximum=20,
                                        doc="cycles between a set-point and the actual "
                                            "position that answers it"),
        "power_timeout_ms": Scalar("float", 2000.0, minimum=1.0,
                                   doc="MC_Power: time for the drive to enable"),
        "reset_timeout_ms": Scalar("float", 1000.0, minimum=1.0,
                                   doc="MC_Reset: time for the drive to leave Fault"),
        "homing": AXIS_HOMING,
        "description": Scalar("str"),
    },
    required=("drive", "counts_per_unit", "limits"),
)

PROJECT_INFO = Record(
    {"name": Scalar("str"), "description": Scalar("str"), "version": Scalar("str")}
)

DEVICE = Record(
    {
        "driver": Scalar("str", doc="driver name (see runtime.drivers.registry)"),
        "task": Scalar("str", doc="task that exchanges the device's data (default: the first)"),
        "description": Scalar("str"),
        "enabled": Scalar("bool", True, doc="false: the device is left out of the run"),
    }
)
"""Settings every device has; the rest go to its driver's ``settings_schema``. The
loader reads these itself (``devices`` is schema-checked as a mapping of anything, as
the driver is only known once ``driver`` is read)."""

DEVICE_COMMON = tuple(DEVICE.fields)


def default_of(record: Record, key: str) -> Any:
    """The default of ``record``'s scalar setting ``key``.

    The section checks fall back on it where a value failed the schema pass (and was
    left out) or where no schema pass fills it in, so each default is written once.

    Parameters
    ----------
    record
        A section's schema (``TASK``, ``PLC``, ``VARIABLE``, ``DEVICE``, ...).
    key
        One of its scalar settings.
    """
    node = record.fields[key]
    if not isinstance(node, Scalar):
        raise TypeError(f"{key!r} is not a scalar setting")
    return node.default


def top_level(extra: dict[str, MapOf | Record] | None = None) -> Record:
    """The schema of the whole file; ``extra`` adds sections owned by other layers."""
    fields: dict[str, object] = {
        "project": PROJECT_INFO,
        "plc": PLC,
        "tasks": MapOf(TASK, min_items=1),
        "variables": MapOf(VARIABLE),
        "devices": MapOf(Scalar("any")),
        "blocks": MapOf(BLOCK),
        "axes": MapOf(AXIS, doc="PLCopen axes, each on one CiA 402 drive"),
        "st_sources": ListOf(Scalar("str"), doc="Structured Text files (globs, relative to "
                                                "the project file) whose FUNCTION_BLOCKs "
                                                "are block types"),
        "st_libraries": ListOf(Scalar("str"), doc="ST library folders (relative to the "
                                                  "project file) compiled with st_sources; "
                                                  "their POUs are also Namespace.Name (the "
                                                  ".plcproj's DefaultNamespace, else the "
                                                  "folder's name)"),
        "trace": TRACE,
        "hmi": MapOf(Scalar("any")),
        "opcua": MapOf(Scalar("any")),
        "simulation": MapOf(Scalar("any")),
    }
    fields.update(extra or {})
    return Record(fields, required=("tasks",))  # type: ignore[arg-type]
