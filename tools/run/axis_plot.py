"""``plc run --plot`` of a project with axes: each axis's position and velocity against
time, beside its limits.

The axes' status variables (``axes.<name>.position``, ``.velocity``, written by each
axis every cycle) are sampled after every cycle of the axis's task, on the cycle thread
(two floats per axis: no I/O there); the figure is drawn after the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from io_config.project import Project
from runtime.motion.axis_status import status_variable_name
from runtime.plc import Plc
from runtime.process_image import Variable
from runtime.task import Task


@dataclass
class _AxisTrack:
    """One axis's samples and limits."""

    name: str
    unit: str
    velocity_limit: float
    position_min: float
    position_max: float
    t_s: list[float] = field(default_factory=list)
    position: list[float] = field(default_factory=list)
    velocity: list[float] = field(default_factory=list)


class AxisPlot:
    """Records every axis of ``project`` while ``plc`` runs; :meth:`draw` makes the PNG.

    Parameters
    ----------
    plc
        The built PLC (its image holds the axes' status variables).
    project
        The project, for the axes' tasks, units and limits.
    """

    def __init__(self, plc: Plc, project: Project) -> None:
        self.tracks: list[_AxisTrack] = []
        for name, spec in project.axes.items():
            c = spec.config
            track = _AxisTrack(name, c.unit, c.velocity, c.position_min, c.position_max)
            self.tracks.append(track)
            position = plc.image[status_variable_name(name, "position")]
            velocity = plc.image[status_variable_name(name, "velocity")]
            task = next(t for t in plc.tasks if t.name == spec.task)

            def observe(t: Task, now_s: float, track: _AxisTrack = track,
                        position: Variable = position, velocity: Variable = velocity) -> None:
                track.t_s.append(now_s)
                track.position.append(float(position.value))
                track.velocity.append(float(velocity.value))

            task.cycle_observers.append(observe)

    def draw(self, path: str, title: str) -> None:
        """Position (top) and velocity (bottom) of every axis against time, each axis's
        limits dashed in its colour (software position limits where set, +-velocity)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 7.5), sharex=True)
        for k, track in enumerate(self.tracks):
            colour = f"C{k}"
            top.plot(track.t_s, track.position, color=colour,
                     label=f"{track.name} ({track.unit})")
            bottom.plot(track.t_s, track.velocity, color=colour,
                        label=f"{track.name} ({track.unit}/s)")
            for limit in (track.position_min, track.position_max):
                if math.isfinite(limit):
                    top.axhline(limit, color=colour, ls="--", lw=0.8)
            for limit in (track.velocity_limit, -track.velocity_limit):
                bottom.axhline(limit, color=colour, ls="--", lw=0.8)
        top.set_ylabel("actual position")
        bottom.set_ylabel("actual velocity")
        bottom.set_xlabel("PLC time (s)")
        top.set_title(f"{title}: axes (dashed: each axis's limits)")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize="small")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
