"""The simulated devices in a process of their own (``simulation.devices: processes``).

The PLC reaches them as it reaches hardware: Modbus TCP on 127.0.0.1 and CAN through
python-can-remote. On the virtual clock a run gives the same report in both modes; a
device process that dies is what dead hardware is: faults and the safe state.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from machine_rig import CAPSULE, CAPSULE_MODBUS, machine_rig

from runtime.plc import PlcState
from tools.cli import main
from tools.sim.device_process import DeviceProcess

PROCESSES = "simulation.devices=processes"


def _report(tmp_path: Path, mode: str) -> dict[str, object]:
    out = tmp_path / f"{mode}.json"
    assert main(["run", str(CAPSULE), "--virtual-time", "--scenario", "intestine",
                 "--duration", "1.5", "--no-hmi", "--quiet", "--report", str(out),
                 "--set", f"simulation.devices={mode}",
                 # The watchdog times real execution, also on the virtual clock: a loaded
                 # test host's slow cycle is not what this test is about.
                 "--set", "plc.watchdog_reaction=warn"]) == 0
    report: dict[str, object] = json.loads(out.read_text())
    return report


def test_plc_run_gives_the_same_scores_with_the_devices_in_their_own_process(
        tmp_path: Path) -> None:
    inside, outside = _report(tmp_path, "in_process"), _report(tmp_path, "processes")
    for key in ("localization", "tracking"):
        assert inside[key] == outside[key], key
    faults = outside["faults"]
    assert isinstance(faults, list)
    assert [f for f in faults if f["code"] != "watchdog"] == []


@pytest.mark.parametrize("config", [CAPSULE, CAPSULE_MODBUS], ids=["canopen", "modbus"])
def test_a_device_process_that_dies_is_detected_and_the_machine_goes_safe(
        config: Path) -> None:
    with machine_rig(config, scenario="intestine", overrides=[PROCESSES]) as rig:
        host = rig.machine.host
        assert isinstance(host, DeviceProcess) and host.pid is not None
        rig.plc.run(0.5)
        assert rig.plc.state is PlcState.RUN and not rig.errors()
        assert set(rig.drive_states().values()) == {"OPERATION_ENABLED"}
        host.kill()
        assert rig.cycles_until(rig.in_error, 60) is not None, \
            [f.as_dict() for f in rig.plc.faults]
        # The twin's truth stops with the devices; the PLC keeps cycling.
        cycles = rig.cycles
        rig.step(20)
        assert rig.cycles == cycles + 20
        assert host.lost is not None
        codes = {(f.source, f.code) for f in rig.errors()}
        assert ("adc", "modbus_timeout") in codes, codes
        drive_codes = {c for s, c in codes if s == "drives"}
        assert drive_codes & {"modbus_timeout", "pdo_timeout", "heartbeat_lost"}, codes
        # A failed send is a bus error, whatever the interface raised.
        assert "device_exception" not in drive_codes, codes
        assert rig.plc.status()["devices"]["adc"]["quality"] == "BAD"
        assert rig.plc.state is PlcState.ERROR


def test_in_process_simulators_are_not_reachable_in_processes_mode() -> None:
    with machine_rig(CAPSULE, overrides=[PROCESSES]) as rig, \
            pytest.raises(RuntimeError, match="own process"):
        _ = rig.machine.adc_sim
