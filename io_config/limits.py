"""Size limits of a project's process image (``plc.limits``), checked before allocating.

A variable's memory is allocated when it is declared, so an ``ARRAY[0..10^9]`` or a
million small variables must be refused from their declared sizes, before the
arrays exist. The caps are configurable, within hard bounds, in the project::

    plc:
      limits:
        max_array_elements: 65536      # elements of one array variable
        max_image_bytes: 16777216      # all variables together (bytes)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from runtime.iec_types import IecType
from runtime.schema import Record, Scalar

DEFAULT_MAX_ARRAY_ELEMENTS = 65_536
DEFAULT_MAX_IMAGE_BYTES = 16 << 20

LIMITS = Record(
    {
        "max_array_elements": Scalar(
            "int", DEFAULT_MAX_ARRAY_ELEMENTS, minimum=1, maximum=10_000_000,
            doc="largest number of elements of one array variable"),
        "max_image_bytes": Scalar(
            "int", DEFAULT_MAX_IMAGE_BYTES, minimum=1024, maximum=1 << 30,
            doc="largest total size of all process-image variables (bytes)"),
    },
    doc="size caps of the process image, checked before memory is allocated",
)

STRING_BYTES = 64
"""Bytes counted per STRING element (a reference plus a short text)."""


def element_bytes(iec_type: IecType) -> int:
    """Memory counted for one element of ``iec_type`` (bytes)."""
    if iec_type is IecType.STRING:
        return STRING_BYTES
    return int(iec_type.dtype.itemsize)


@dataclass
class ImageBudget:
    """Running total of the process image's size against ``plc.limits``.

    Attributes
    ----------
    max_array_elements
        Cap on one array's element count.
    max_image_bytes
        Cap on the sum of all variables (bytes).
    used_bytes
        Bytes taken so far.
    """

    max_array_elements: int = DEFAULT_MAX_ARRAY_ELEMENTS
    max_image_bytes: int = DEFAULT_MAX_IMAGE_BYTES
    used_bytes: int = 0

    @classmethod
    def from_settings(cls, plc: Mapping[str, Any]) -> ImageBudget:
        """The caps of a checked ``plc:`` section (defaults when absent)."""
        limits = plc.get("limits") or {}
        return cls(int(limits.get("max_array_elements", DEFAULT_MAX_ARRAY_ELEMENTS)),
                   int(limits.get("max_image_bytes", DEFAULT_MAX_IMAGE_BYTES)))

    def take(self, iec_type: IecType, shape: tuple[int, ...]) -> str | None:
        """Count one variable; the problem (the variable must not be created) or None.

        Parameters
        ----------
        iec_type, shape
            The declared type; ``shape`` is ``()`` or ``(n,)`` and may be astronomically
            large (it is only multiplied, never allocated).
        """
        count = 1
        for n in shape:
            count *= n
        if shape and count > self.max_array_elements:
            return (f"expected an array of at most {self.max_array_elements} elements "
                    f"(plc.limits.max_array_elements), found {count}")
        size = count * element_bytes(iec_type)
        if self.used_bytes + size > self.max_image_bytes:
            return (f"expected the process image to stay within {self.max_image_bytes} bytes "
                    f"(plc.limits.max_image_bytes); this variable ({size} bytes) would bring "
                    f"it to {self.used_bytes + size}")
        self.used_bytes += size
        return None
