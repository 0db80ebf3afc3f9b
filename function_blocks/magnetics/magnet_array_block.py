"""Parameters shared by every block that models the magnet seen by the Hall array."""

from __future__ import annotations

from function_blocks.magnetics.field_model import FieldModel
from function_blocks.magnetics.model_factory import make_field_model
from function_blocks.magnetics.sensor_array import SensorArray
from runtime.function_block import FunctionBlock, Param
from runtime.iec_types import IecType


class MagnetArrayBlock(FunctionBlock):
    """Base of the blocks that need the magnet (field model) and the array geometry.

    Subclasses call :meth:`field_model` and :meth:`sensor_array` in their ``setup``.
    """

    model = Param[str](IecType.STRING, default="cylinder", doc="'cylinder' or 'dipole'",
                       choices=("cylinder", "dipole"))
    remanence_T = Param[float](IecType.LREAL, default=1.32, minimum=0.01, maximum=2.0,
                               unit="T")
    diameter_mm = Param[float](IecType.LREAL, default=20.0, minimum=0.1, unit="mm")
    height_mm = Param[float](IecType.LREAL, default=10.0, minimum=0.1, unit="mm")
    pitch_mm = Param[float](IecType.LREAL, default=8.0, minimum=0.1, unit="mm")
    rows = Param[int](IecType.INT, default=5, minimum=1, maximum=64)
    cols = Param[int](IecType.INT, default=5, minimum=1, maximum=64)

    def field_model(self) -> FieldModel:
        """The field model of the configured magnet.

        Raises
        ------
        ValueError
            For an unknown model name.
        """
        return make_field_model(self.model, self.remanence_T, self.diameter_mm,
                                self.height_mm)

    def sensor_array(self, three_axis: bool = False) -> SensorArray:
        """The configured rows x cols grid, ``pitch_mm`` apart."""
        return SensorArray.grid(int(self.rows), int(self.cols), float(self.pitch_mm),
                                three_axis=three_axis)
