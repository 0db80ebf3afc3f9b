"""``plc baseline``: capture the Hall baseline with the magnet away, and save it.

The operator removes the magnet (the simulated machine removes it by itself), the
command runs the project until the ADC block has averaged its ``baseline_samples``
cycles, and writes a ``hall_baseline`` file. Point the block at it with
``params_file: FILE`` and the baseline is subtracted from then on.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import yaml

from io_config.builder import make_clock
from runtime.errors import ConfigError, PlcError
from runtime.plc import PlcState
from runtime.task import WatchdogReaction
from tools.run.project_loading import load

SETTLE_CYCLES = 10
"""Cycles to let the filters and the fieldbus settle before the capture starts."""


def capture_baseline(config: str, overrides: list[str], output: str, samples: int) -> int:
    """Run the capture and write ``output``; returns the exit code."""
    from function_blocks.acquisition.adc import AdcToField
    from function_blocks.acquisition.calibration import HallBaseline, serialize_baseline
    from tools.simulation.machine import SimulatedMachine
    from tools.simulation.project_simulation import running_plc

    project = load(config, [*overrides])
    adc_blocks = [b for b, spec in project.blocks.items() if issubclass(spec.cls, AdcToField)]
    if not adc_blocks:
        raise ConfigError([f"{project.path}:1:1: blocks: expected an AdcToField block "
                           "(function_blocks.acquisition.adc:AdcToField)"])
    name = adc_blocks[0]
    # The sample count as an override, checked like any --set: the project stays as loaded.
    project = load(config, [*overrides, f"blocks.{name}.params.baseline_samples={samples}"])
    spec = project.blocks[name]
    simulated = bool(project.section("simulation"))
    clock = make_clock(project, virtual=simulated)
    machine = SimulatedMachine.from_project(project, "static", clock)
    if machine is not None:
        machine.set_magnet_present(False)
    else:
        print("plc baseline: remove the magnet from the sensing volume now; "
              "capturing in 3 s (Ctrl-C aborts)", file=sys.stderr)
        time.sleep(3.0)
    with running_plc(project, clock, machine, capture_baseline=False) as plc:
        # Commissioning: with the magnet away the estimator keeps cold-starting, whose
        # long cycles must not trip the machine into its safe state here.
        plc.settings.watchdog_reaction = WatchdogReaction.WARN
        block = next(b for b in plc.blocks() if b.name == name)
        assert isinstance(block, AdcToField)
        dt = plc.tasks[0].config.interval_s
        plc.run(SETTLE_CYCLES * dt)
        wire = spec.inputs.get("capture_baseline")
        if wire is not None and wire.names:
            plc.image[wire.names[0]].set(True)
        else:
            block.capture_baseline = True
        budget_cycles = samples * 3 + 100
        for _ in range(budget_cycles):
            plc.run(dt)
            if plc.state is PlcState.ERROR:
                raise PlcError("the PLC went to ERROR during the capture: "
                               + "; ".join(f"{f.source}: {f.message}" for f in plc.faults[-3:]))
            if block.baseline_ready and not block.baseline_busy:
                break
        else:
            raise PlcError(f"the baseline capture did not finish within {budget_cycles} cycles")
        baseline = HallBaseline(block.baseline_in_use_mT.copy(), samples, plc.time_s)
        text = yaml.safe_dump(serialize_baseline(baseline), sort_keys=False)
        Path(output).write_text(f"# Hall baseline of {config}, captured by plc baseline\n"
                                + text)
        mean = float(baseline.baseline_mT.mean())
        print(f"{output}: baseline of {len(baseline.baseline_mT)} channels from {samples} "
              f"samples (mean {mean:+.4f} mT); use it with 'params_file: {output}' on "
              f"block {name}")
        return 0
