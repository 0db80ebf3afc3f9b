"""Field models by name, as configured in a project."""

from __future__ import annotations

from enum import Enum

from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.dipole import DipoleModel
from function_blocks.magnetics.field_model import FieldModel


class ModelKind(Enum):
    """Field models the estimator can use."""

    CYLINDER = "cylinder"
    DIPOLE = "dipole"


def make_field_model(kind: str | ModelKind, remanence_T: float = 1.32,
                     diameter_mm: float = 20.0, height_mm: float = 10.0) -> FieldModel:
    """Build a field model.

    Parameters
    ----------
    kind
        ``"cylinder"`` (exact) or ``"dipole"``.
    remanence_T, diameter_mm, height_mm
        Magnet (T, mm).

    Raises
    ------
    ValueError
        For an unknown model name, listing the known ones.
    """
    try:
        model_kind = ModelKind(kind.lower() if isinstance(kind, str) else kind)
    except ValueError:
        known = ", ".join(k.value for k in ModelKind)
        raise ValueError(f"expected model one of {known}, found {kind!r}") from None
    if model_kind is ModelKind.CYLINDER:
        return CylinderModel(remanence_T, diameter_mm, height_mm)
    return DipoleModel(remanence_T, diameter_mm, height_mm)
