"""A small project for online-change tests: an ST counter, a Python block, files in a
temporary folder, and a PLC on the virtual clock that cycles while a change is made."""

from __future__ import annotations

import sys
import threading
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from io_config.builder import build_plc
from runtime.clock import VirtualClock
from runtime.plc import Plc
from tools.run.online_change_service import OnlineChangeService
from tools.run.project_loading import load

COUNTER_ST = """\
VAR_GLOBAL g_exits : DINT; END_VAR

FUNCTION_BLOCK FB_Counter
VAR_INPUT enable : BOOL; END_VAR
VAR_OUTPUT count : DINT; exits : DINT; END_VAR
VAR n : DINT; END_VAR
IF enable THEN n := n + STEP; END_IF
count := n;
exits := g_exits;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_Extra
VAR_OUTPUT ticks : DINT; END_VAR
ticks := ticks + 1;
END_FUNCTION_BLOCK
METHOD FB_exit : BOOL
VAR_INPUT bInCopyCode : BOOL; END_VAR
g_exits := g_exits + 1;
END_METHOD
"""

GAIN_PY = """\
from runtime.function_block import CycleContext, FunctionBlock, Output, Param
from runtime.iec_types import IecType


class Gain(FunctionBlock):
    K = Param[float](IecType.LREAL, default=1.0, minimum=0.0)
    OUT = Output[float](IecType.LREAL)

    def setup(self) -> None:
        self.calls = 0

    def call(self, ctx: CycleContext) -> None:
        self.calls += 1
        self.OUT = self.K * self.calls * FACTOR
"""

PROJECT = """\
tasks:
  main: {{interval_ms: 10}}
variables:
  run: {{type: BOOL, initial: true}}
  count: {{type: DINT}}
  exits: {{type: DINT}}
  gain_out: {{type: LREAL}}
  sensor: {{type: LREAL, area: input}}
{variables}
blocks:
  counter:
    type: FB_Counter
    inputs: {{enable: run}}
    outputs: {{count: count, exits: exits}}
  gain:
    type: {gain}:Gain
    params: {{K: {k}}}
    outputs: {{OUT: gain_out}}
{blocks}
st_sources: [counter.st]
"""


@dataclass
class OnlineRig:
    """The files, the PLC and its online-change service."""

    folder: Path
    module: str
    plc: Plc
    service: OnlineChangeService

    @property
    def config(self) -> Path:
        return self.folder / "project.yaml"

    def write(self, step: int = 1, factor: float = 1.0, k: float = 1.0, variables: str = "",
              blocks: str = "", interval_ms: int = 10) -> None:
        """Write the project's files (ST step, Python factor, parameter K, extras)."""
        write_files(self.folder, self.module, step, factor, k, variables, blocks,
                    interval_ms)

    def value(self, name: str) -> Any:
        return self.plc.image[name].value

    def change(self, dry_run: bool = False, config: str | None = None,
               by: str = "test") -> dict[str, Any]:
        """Ask for an online change while the PLC cycles on the virtual clock."""
        answer: dict[str, Any] = {}
        errors: list[BaseException] = []

        def ask() -> None:
            try:
                answer.update(self.service.change(config, dry_run, by))
            except BaseException as err:  # handed to the test thread
                errors.append(err)

        thread = threading.Thread(target=ask, name="online-change-test")
        thread.start()
        for _ in range(100_000):  # bounded: 1000 s of PLC time
            if not thread.is_alive():
                break
            self.plc.run(0.01)
        thread.join(10.0)
        if errors:
            raise errors[0]
        return answer


def write_files(folder: Path, module: str, step: int = 1, factor: float = 1.0,
                k: float = 1.0, variables: str = "", blocks: str = "",
                interval_ms: int = 10) -> None:
    (folder / "counter.st").write_text(COUNTER_ST.replace("STEP", str(step)))
    (folder / f"{module}.py").write_text(GAIN_PY.replace("FACTOR", repr(factor)))
    text = PROJECT.format(variables=variables, blocks=blocks, gain=module, k=k)
    (folder / "project.yaml").write_text(text.replace("interval_ms: 10",
                                                      f"interval_ms: {interval_ms}"))


def make_rig(folder: Path) -> OnlineRig:
    """Write the project, build its PLC on the virtual clock, install the service."""
    module = f"oc_gain_{uuid.uuid4().hex[:8]}"
    write_files(folder, module)
    sys.path.insert(0, str(folder))
    project = load(str(folder / "project.yaml"))
    plc = build_plc(project, VirtualClock())
    service = OnlineChangeService(plc, project, str(folder / "project.yaml"))
    service.install()
    return OnlineRig(folder, module, plc, service)


def drop_rig(rig: OnlineRig) -> None:
    """Close the PLC and forget the rig's module."""
    rig.plc.close()
    sys.modules.pop(rig.module, None)
    if str(rig.folder) in sys.path:
        sys.path.remove(str(rig.folder))
