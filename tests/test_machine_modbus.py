"""The capsule machine with its four winch drives on Modbus TCP
(io_config/capsule_tracking_modbus.yaml): same logic, other bus, tracking on."""

from __future__ import annotations

import pytest
from machine_rig import CAPSULE_MODBUS, machine_rig

from runtime.plc import PlcState


@pytest.mark.parametrize("devices", ["in_process", "processes"])
def test_modbus_drives_track_a_piece_of_the_intestine_path(devices: str) -> None:
    with machine_rig(CAPSULE_MODBUS, scenario="intestine",
                     overrides=[f"simulation.devices={devices}"]) as rig:
        rig.plc.run(3.0)
        status = rig.plc.status()
        report = rig.machine.report()
        assert rig.plc.state is PlcState.RUN
        assert not rig.errors(), [f.as_dict() for f in rig.errors()]
        drives = status["devices"]["drives"]
        assert drives["kind"] == "modbus_drives"
        assert {d["state"] for d in drives["drives"].values()} == {"OPERATION_ENABLED"}
        assert drives["stats"]["timeouts"] == 0
        assert status["cycles"] == 300
        trk = report["tracking"]
        assert trk["samples"] == 250
        assert trk["rmse_mm"]["x"] < 1.0 and trk["rmse_mm"]["y"] < 1.0, trk["rmse_mm"]
        # The robot really followed the magnet (the drives moved the EE).
        ee_x, ee_y = trk["ee_range_mm"]["x"], trk["ee_range_mm"]["y"]
        assert max(ee_x[1] - ee_x[0], ee_y[1] - ee_y[0]) > 10.0, trk["ee_range_mm"]
        # The EE from the drives' feedback (FK) agrees with the true EE of the twin.
        fk = trk["ee_fk_error_rmse_mm"]
        assert fk["x"] < 1.0 and fk["y"] < 1.0, fk
