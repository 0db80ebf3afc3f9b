"""The live self-calibration: a sequence block added to the project, run on the machine.

:func:`add_calibration_sequence` changes a loaded project the way an engineer would
in TwinCAT: one more block (:class:`CalibrationSequence`) in the task of the motion
axis, after the acquisition block and before the axis, and the axis's target inputs
wired to the sequence instead of the tracker. The drives, the ADC module and every
other block stay as they are; the acquisition block records raw sensors
(``calibration_enabled: false``) so the fit sees the gains it has to find. The loaded
project is left as it was, so its caller can still build the project as written.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

from function_blocks.acquisition.adc import AdcToField
from function_blocks.acquisition.calibration_sequence import CalibrationSequence
from function_blocks.cdpr.motion_axis import CdprMotionAxis
from io_config.project import BlockSpec, Project, Wire
from runtime.address import Area
from runtime.errors import ConfigError
from runtime.iec_types import IecType
from runtime.process_image import Variable

SEQUENCE_BLOCK = "calibration_sequence"
TARGET_X = "calibration.target_x_mm"
TARGET_Y = "calibration.target_y_mm"


@dataclass(frozen=True)
class CalibrationWiring:
    """Names of what the live calibration uses in the project."""

    adc_block: str
    axis_block: str
    sequence_block: str
    estimator_block: str | None


def _one(project: Project, cls: type, what: str) -> str:
    found = [name for name, spec in project.blocks.items() if issubclass(spec.cls, cls)]
    if not found:
        raise ConfigError([f"{project.path}:1:1: blocks: the live calibration needs a "
                           f"{what} block ({cls.__module__}:{cls.__name__})"])
    return found[0]


def add_calibration_sequence(project: Project, params: dict[str, object]
                             ) -> tuple[Project, CalibrationWiring]:
    """A copy of ``project`` with the sequence block added and the axis targets rewired.

    Parameters
    ----------
    project
        A loaded, validated project with an ``AdcToField`` and a ``CdprMotionAxis``;
        it is not changed.
    params
        Parameters of the sequence block (``half_width_mm``, ``points_per_side``, ...).

    Returns
    -------
    tuple[Project, CalibrationWiring]
        The changed copy and the names of the blocks the calibration uses in it.

    Raises
    ------
    ConfigError
        When a block is missing or the ADC and the axis run in different tasks.
    """
    from function_blocks.magnetics.lm_block import LmPoseEstimator

    # Deep, as the changes reach into block specs, their wires and params and the
    # task's block list; the copy shares nothing the caller could see change.
    calibrated = copy.deepcopy(project)
    adc_name = _one(calibrated, AdcToField, "acquisition (AdcToField)")
    axis_name = _one(calibrated, CdprMotionAxis, "motion axis (CdprMotionAxis)")
    estimators = [n for n, s in calibrated.blocks.items() if issubclass(s.cls, LmPoseEstimator)]
    adc, axis = calibrated.blocks[adc_name], calibrated.blocks[axis_name]
    if adc.task != axis.task:
        raise ConfigError([f"{calibrated.path}:1:1: blocks.{axis_name}: the live calibration "
                           f"needs {adc_name} and {axis_name} in one task"])
    field = adc.outputs.get("field_mT")
    if field is None or not field.names:
        raise ConfigError([f"{calibrated.path}:1:1: blocks.{adc_name}.outputs.field_mT: wire "
                           "it to a variable for the live calibration"])
    for name in (TARGET_X, TARGET_Y):
        calibrated.variables[name] = Variable(name, Area.MEMORY, IecType.LREAL, unit="mm",
                                              description="EE target of the calibration")
    inputs = {"field_mT": field}
    valid = adc.outputs.get("valid")
    if valid is not None:
        inputs["valid"] = valid
    for port in ("ee_x_mm", "ee_y_mm", "in_position"):
        wire = axis.outputs.get(port)
        if wire is None or not wire.names:
            raise ConfigError([f"{calibrated.path}:1:1: blocks.{axis_name}.outputs.{port}: "
                               "wire it to a variable for the live calibration"])
        inputs[port] = wire
    outputs = {"target_x_mm": Wire((TARGET_X,)), "target_y_mm": Wire((TARGET_Y,))}
    shapes = {"field_mT": calibrated.variables[field.names[0]].shape}
    if valid is not None:
        shapes["valid"] = calibrated.variables[valid.names[0]].shape
    checked = {k: CalibrationSequence.ports_of("param")[k].check(v) for k, v in params.items()}
    calibrated.blocks[SEQUENCE_BLOCK] = BlockSpec(
        SEQUENCE_BLOCK, CalibrationSequence, checked, shapes, inputs, outputs, axis.task,
        ("blocks", SEQUENCE_BLOCK))
    axis.inputs["target_x_mm"] = Wire((TARGET_X,))
    axis.inputs["target_y_mm"] = Wire((TARGET_Y,))
    order = calibrated.tasks[axis.task].blocks
    order.insert(order.index(axis_name), SEQUENCE_BLOCK)
    adc.params["calibration_enabled"] = False
    return calibrated, CalibrationWiring(adc_name, axis_name, SEQUENCE_BLOCK,
                                         estimators[0] if estimators else None)
