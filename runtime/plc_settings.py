"""The PLC-wide settings (the project's ``plc:`` section)."""

from __future__ import annotations

from dataclasses import dataclass, field

from runtime.realtime import RealtimeSettings
from runtime.task import WatchdogReaction


@dataclass
class PlcSettings:
    """PLC-wide settings.

    Attributes
    ----------
    base_tick_s
        Base tick (s) of the scheduler.
    watchdog_reaction
        What a tripped watchdog does.
    autostart
        Go to RUN after boot.
    snapshot_interval_s
        How often the cycle thread publishes a snapshot for the HMI (s).
    realtime
        OS real-time settings for the cycle thread.
    """

    base_tick_s: float = 0.001
    watchdog_reaction: WatchdogReaction = WatchdogReaction.WARN
    autostart: bool = True
    snapshot_interval_s: float = 0.05
    realtime: RealtimeSettings = field(default_factory=RealtimeSettings)
