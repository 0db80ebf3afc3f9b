"""Done-when of the generic CANopen mapping: a CiA 402 drive described by a vendor EDS
(io_config/eds/nm_s200.eds, not ours) with velocity 0x606C and torque 0x6077 in TPDO2
runs the capsule project, on the virtual clock with the simulated drives."""

from __future__ import annotations

from machine_rig import CONFIG_DIR, WINCHES, machine_rig

from io_config.project import load_project
from runtime.address import Area
from runtime.iec_types import IecType
from runtime.plc import PlcState
from runtime.process_image import Quality

VENDOR = CONFIG_DIR / "capsule_tracking_vendor_drives.yaml"


def test_vendor_project_declares_velocity_and_torque_with_eds_types() -> None:
    project = load_project(VENDOR)
    vel = project.variables["drives.winch1.velocity_actual"]
    torque = project.variables["drives.winch3.torque_actual"]
    assert (vel.area, vel.iec_type) == (Area.INPUT, IecType.DINT)  # INTEGER32
    assert (torque.area, torque.iec_type) == (Area.INPUT, IecType.INT)  # INTEGER16
    assert torque.description == "0x6077sub0 Torque Actual Value (TPDO2, node 3)"


def test_vendor_drives_run_the_capsule_machine_with_velocity_and_torque() -> None:
    with machine_rig(VENDOR, scenario="intestine") as rig:
        seen_velocity: set[int] = set()
        seen_torque: set[int] = set()
        consistent = moving = 0
        last: dict[str, int] = {}
        for _ in range(150):
            rig.step()
            for winch in WINCHES:
                v = rig.plc.image[f"drives.{winch}.velocity_actual"]
                t = rig.plc.image[f"drives.{winch}.torque_actual"]
                p = int(rig.value(f"drives.{winch}.position_actual"))
                if v.quality is Quality.GOOD:
                    seen_velocity.add(int(v.value))
                    seen_torque.add(int(t.value))
                    # TPDO1 and TPDO2 answer the same SYNC: the velocity is the position
                    # step over the 10 ms period while the drive follows its target.
                    if winch in last and int(v.value) != 0:
                        moving += 1
                        step_per_s = (p - last[winch]) / 0.01
                        consistent += abs(step_per_s - int(v.value)) <= 0.02 * abs(
                            int(v.value)) + 101
                last[winch] = p
        status = rig.plc.status()["devices"]["drives"]
        assert rig.state() is PlcState.RUN, [f.as_dict() for f in rig.errors()]
        assert not rig.errors()
        assert {d["state"] for d in status["drives"].values()} == {"OPERATION_ENABLED"}
        assert {d["node_state"] for d in status["drives"].values()} == {"operational"}
        assert all(not d["malformed_frames"] for d in status["drives"].values())
        # The intestine scenario moves the end effector: the drives report motion.
        assert len(seen_velocity) > 10 and any(v != 0 for v in seen_velocity)
        assert any(t != 0 for t in seen_torque)
        assert all(-1000 <= t <= 1000 for t in seen_torque)
        assert moving > 40 and consistent >= 0.9 * moving, (consistent, moving)
