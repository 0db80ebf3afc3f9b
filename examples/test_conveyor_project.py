"""A user's compliance tests of the conveyor demo (CiA 401 panel, Modbus I/O coupler).

``plc_run`` serves the project's devices from its ``device_simulation`` section: the
panel on an in-process CAN bus, the coupler on 127.0.0.1 with the belt behind it, and
the scripted operator who presses start at 0.5 s. The PLC reaches them only through
its drivers, as it would the real cell; on the virtual clock a run is reproducible.
"""

from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[1] / "io_config" / "conveyor_demo.yaml"


def test_start_runs_the_belt_and_the_boxes_out_are_counted(plc_run):
    # 8 s of the 10 ms task: the first box reaches the exit eye about 6 s after start.
    result = plc_run(PROJECT, cycles=800, record=["coupler.motor", "box_count"])
    result.assert_state("run")
    result.assert_no_faults("error")  # a loaded host may warn of the watchdog
    result.assert_value("coupler.motor", cycle=40, expected=False)  # before the start
    result.assert_value("coupler.motor", cycle=70, expected=True)
    assert result.value("box_count", cycle=-1) >= 1
    assert result.value("box_count", cycle=-1) == result.report["device_simulation"][
        "plant"]["delivered"]


def test_batch_done_at_the_batch_size(plc_run):
    result = plc_run(PROJECT, cycles=800, record=["batch_done"],
                     overrides=["variables.batch_size.initial=1"])
    result.assert_value("batch_done", cycle=70, expected=False)
    result.assert_value("batch_done", cycle=-1, expected=True)


def test_no_panel_on_the_bus_stops_the_start(plc_run):
    # Against the devices the YAML names (on a rig: --plc-devices real and its bus):
    # here nothing answers on the panel's bus, so the PLC refuses to start.
    from runtime.errors import PlcError

    with pytest.raises(PlcError, match="no boot-up"):
        plc_run(PROJECT, cycles=10, simulate=False)
