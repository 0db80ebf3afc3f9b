"""Schemas of a project's ``simulation:`` section (the simulated machine) and its
``device_simulation:`` section (the generic devices, :mod:`tools.simulation.device_simulation`).

Kept apart from the simulators, so that reading a project (``plc validate``) does not
import them."""

from __future__ import annotations

from runtime.schema import ListOf, MapOf, Record, Scalar

MAGNET = Record({
    "diameter_mm": Scalar("float", 20.0, minimum=0.1),
    "height_mm": Scalar("float", 10.0, minimum=0.1),
    "remanence_T": Scalar("float", 1.32, minimum=0.01, maximum=2.0),
})

ERROR_MODEL = Record({
    "name": Scalar("str", "standard", choices=("standard", "none")),
    "hall_noise_mT": Scalar("float", minimum=0.0),
    "hall_offset_mT": Scalar("float", minimum=0.0),
    "earth_bz_mT": Scalar("float"),
    "hall_gain_pct": Scalar("float", minimum=0.0),
    "anchor_sigma_mm": Scalar("float", minimum=0.0),
    "drum_radius_error_pct": Scalar("float"),
})

SIMULATION_SCHEMA = Record({
    "enabled": Scalar("bool", True),
    "scenario": Scalar("str", "static",
                       choices=("static", "helical", "rotation", "jig", "intestine",
                                "resting")),
    "loop": Scalar("bool", True,
                   doc="play the scenario in a loop (forward, then back) when the command "
                       "line names none; a --scenario run ends with its path"),
    "seed": Scalar("int", 1, minimum=0),
    "devices": Scalar("str", "in_process", choices=("in_process", "processes"),
                      doc="where the simulated devices run: threads of the PLC's process, "
                          "or a process of their own (Modbus TCP, CAN bridge)"),
    "magnet": MAGNET,
    "error_model": ERROR_MODEL,
    "adc_device": Scalar("str", "adc", doc="device served by the simulated ADC module"),
    "drive_devices": ListOf(Scalar("str"), doc="devices served by the simulated drives"),
    "axis_block": Scalar("str", doc="CDPR motion-axis block (geometry source)"),
    "estimator_block": Scalar("str", doc="pose estimator block"),
    "tracking_block": Scalar("str", doc="tracking controller block"),
    "global_estimate": ListOf(Scalar("str"), min_items=3, max_items=3,
                              doc="variables of the scored global x, y, z (default: the "
                                  "tracking block's magnet_x/y/z_mm)"),
    "orientation_estimate": ListOf(Scalar("str"), min_items=2, max_items=2,
                                   doc="variables of the scored theta, phi (default: the "
                                       "estimator block's theta_deg, phi_deg)"),
    "intestine_speed_mm_s": Scalar("float", minimum=0.1, maximum=500.0),
    "static_height_mm": Scalar("float", 40.0, minimum=15.0, maximum=150.0,
                               doc="magnet height of the static scenario"),
    "truth_variables": Scalar("bool", True, doc="publish the true magnet pose as sim.*"),
    "options": MapOf(Scalar("any")),
})


OPERATOR_STEP = Record(
    {
        "at_s": Scalar("float", minimum=0.0, doc="PLC time of the action (s)"),
        "device": Scalar("str", doc="canopen device"),
        "node_id": Scalar("int", minimum=1, maximum=127),
        "object": Scalar("str", doc="'0x6000.1' style object of the node"),
        "value": Scalar("int"),
    },
    required=("at_s", "device", "node_id", "object", "value"),
)

DRIVE_FAULT_STEP = Record(
    {
        "at_s": Scalar("float", minimum=0.0, doc="PLC time of the fault (s)"),
        "device": Scalar("str", doc="canopen or modbus_drives device"),
        "drive": Scalar("str", doc="CiA 402 drive of the device"),
        "error_code": Scalar("int", 0x2310, minimum=1, maximum=0xFFFF,
                             doc="0x603F error code (CANopen: the EMCY's), default "
                                 "0x2310 over-current"),
    },
    required=("at_s", "device", "drive"),
)

HOME_SWITCH = Record(
    {
        "device": Scalar("str", doc="canopen device"),
        "drive": Scalar("str", doc="CiA 402 drive of the device"),
        "edge_counts": Scalar("float", doc="where the switch changes state, in the "
                                           "drive's counts at start (active above)"),
    },
    required=("device", "drive", "edge_counts"),
)

DEVICE_SIMULATION_SCHEMA = Record(
    {
        "enabled": Scalar("bool", True),
        "plant": Record({"kind": Scalar("str", "conveyor", choices=("conveyor",)),
                         "device": Scalar("str", doc="modbus device the plant is wired to")},
                        required=("device",)),
        "operator": ListOf(OPERATOR_STEP, doc="scripted operator actions"),
        "drive_faults": ListOf(DRIVE_FAULT_STEP, doc="scripted drive faults: the drive "
                               "starts its fault reaction (CANopen: with an EMCY)"),
        "home_switches": ListOf(HOME_SWITCH, doc="home switches of simulated CANopen "
                                "drives' winches (homing mode 6, methods 19 and 20)"),
    },
    doc="simulated generic devices (plc run, check-cycle, check-determinism, plc_run)",
)
