"""A user's compliance tests of the capsule-tracking project, as they would run in CI.

The ``plc_run`` fixture and the ``plc_realtime`` marker come from capsule-plc's pytest
plugin (registered when the package is installed). On the virtual clock a run is
reproducible, so these tests never flake; the timing test runs on the real clock
and only where the machine grants real-time scheduling.
"""

from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[1] / "io_config" / "capsule_tracking.yaml"


def test_pose_converges_on_the_static_magnet(plc_run):
    # 60 cycles of the 10 ms capsule task on the virtual clock, simulated devices.
    result = plc_run(PROJECT, cycles=60, record=["pose.ok", "pose.z_mm"],
                     overrides=["simulation.scenario=static", "simulation.seed=1"])
    result.assert_state("run")
    result.assert_no_faults("error")
    assert all(result.values("pose.ok")[5:])
    # The simulated magnet sits 40 mm above the array.
    result.assert_value("pose.z_mm", cycle=-1, expected=40.0, abs_tol=0.5)


def test_no_module_at_the_given_address_stops_the_start(plc_run):
    # Against given hosts instead of the simulated machine: here an address where no
    # ADC module listens, so the PLC refuses to start (on a rig: the rig's address).
    from runtime.errors import PlcError

    with pytest.raises(PlcError, match="cannot connect"):
        plc_run(PROJECT, cycles=20, simulate=False, overrides=["devices.adc.port=9"])


@pytest.mark.plc_realtime
def test_cycle_budgets_on_the_real_clock(plc_run):
    # The budgets of the YAML (tasks.capsule.budgets), 3 s of real time.
    result = plc_run(PROJECT, cycles=300, virtual=False)
    result.assert_budgets()
    result.assert_state("run")
