"""What the master knows of one node's life: booted, configured, absent, wrong device."""

from __future__ import annotations

from enum import Enum


class NodeState(Enum):
    """Master-side state of a node (not its NMT state)."""

    WAITING = "waiting"
    """Reset sent, no boot-up yet."""
    CONFIGURING = "configuring"
    """Identity check and SDO configuration under way (an optional node, late boot)."""
    OPERATIONAL = "operational"
    """Configured and started: its PDOs are exchanged every cycle."""
    MISSING = "missing"
    """Optional node that did not boot; configured when its boot-up arrives."""
    WRONG_DEVICE = "wrong_device"
    """Answered with another device type or identity: left unconfigured (a fault)."""
    FAILED = "failed"
    """Optional node whose configuration failed: left unconfigured (a warning)."""

    @property
    def active(self) -> bool:
        """The node takes part in the cyclic exchange."""
        return self is NodeState.OPERATIONAL
