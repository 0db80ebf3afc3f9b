"""The PLC's lifecycle state and the operator commands that move it.

A module of its own, without the runtime's heavy imports, so that communication
servers in other processes (HMI, OPC UA) name the same enums as the PLC.
"""

from __future__ import annotations

from enum import Enum


class PlcState(Enum):
    """Lifecycle state of the PLC."""

    STOP = "STOP"
    """I/O runs, blocks do not, outputs at their safe values."""
    RUN = "RUN"
    """Blocks run every cycle."""
    ERROR = "ERROR"
    """The safe state after an ERROR fault; ``ack`` leads back to STOP."""


class PlcCommand(Enum):
    """Operator commands, applied at the next cycle boundary."""

    START = "start"
    STOP = "stop"
    QUICK_STOP = "quick_stop"
    ACK = "ack"
    RESET = "reset"
    """Cold reset: blocks and variables back to their initial values (not on the HMI)."""


OPERATOR_COMMANDS: frozenset[PlcCommand] = frozenset(
    {PlcCommand.START, PlcCommand.STOP, PlcCommand.QUICK_STOP, PlcCommand.ACK})
"""The commands a communication server (HMI, OPC UA) may send."""
