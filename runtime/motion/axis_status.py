"""The status variables of an axis: ``axes.<name>.state``, ``.position``, ``.velocity``,
``.error_id``, written every cycle by the axis's cycle block
(:class:`~function_blocks.motion.axis_cycle.AxisCycle`)."""

from __future__ import annotations

from runtime.address import Area
from runtime.iec_types import IecType
from runtime.process_image import Variable

#: Output port of the axis's cycle block -> the status variable's last name part.
STATUS_PORTS = ("state", "position", "velocity", "error_id")


def status_variable_name(axis: str, port: str) -> str:
    """``axes.<axis>.<port>``."""
    return f"axes.{axis}.{port}"


def axis_status_variables(axis: str, unit: str) -> list[Variable]:
    """The four status variables of ``axis`` (read-only memory variables).

    Parameters
    ----------
    axis
        The axis's name in the project's ``axes:``.
    unit
        Its position unit (``mm``).
    """
    return [
        Variable(status_variable_name(axis, "state"), Area.MEMORY, IecType.STRING,
                 description=f"axis {axis}: PLCopen state"),
        Variable(status_variable_name(axis, "position"), Area.MEMORY, IecType.LREAL,
                 unit=unit, description=f"axis {axis}: actual position"),
        Variable(status_variable_name(axis, "velocity"), Area.MEMORY, IecType.LREAL,
                 unit=f"{unit}/s", description=f"axis {axis}: actual velocity"),
        Variable(status_variable_name(axis, "error_id"), Area.MEMORY, IecType.UINT,
                 description=f"axis {axis}: AxisErrorID (0: none)"),
    ]
