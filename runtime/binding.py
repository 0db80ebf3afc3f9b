"""Wiring of function-block ports to process-image variables.

A binding is resolved once at build time into small copy operations, so each cycle
moves values with plain attribute stores and one ``np.copyto`` per array, with no
lookups by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from runtime.errors import NonFiniteOutputError
from runtime.function_block import FunctionBlock
from runtime.process_image import Quality, Variable


@dataclass
class PortBinding:
    """One port wired to one variable, or an array port to a list of scalar variables.

    Attributes
    ----------
    port
        Port name on the block.
    variables
        The wired variable; several for a gathered/scattered array port.
    constant
        A constant fed to an input instead of a variable.
    gather
        True when an array port is wired element-wise to a list of scalar variables.
    negate
        Feed the logical NOT of a BOOL variable (``IN: NOT door.closed``).
    """

    port: str
    variables: tuple[Variable, ...] = ()
    constant: Any = None
    gather: bool = False
    negate: bool = False



class BlockCall:
    """A block instance with its resolved input and output copies.

    Parameters
    ----------
    block
        The function-block instance.
    inputs, outputs
        Port bindings; outputs must not be constants.
    """

    def __init__(
        self, block: FunctionBlock, inputs: list[PortBinding], outputs: list[PortBinding]
    ) -> None:
        self.block = block
        self.inputs = inputs
        self.outputs = outputs
        d = block.__dict__
        for b in inputs:
            if not b.variables:
                d[b.port] = _fit(d[b.port], b.constant)
        # Checked before the copy, so a NaN never reaches a variable declared finite.
        self._finite = [b for b in outputs if any(v.finite for v in b.variables)]

    def load_inputs(self) -> None:
        """Copy the wired variables into the block's inputs (start of its call)."""
        d = self.block.__dict__
        q = self.block.input_qualities
        for b in self.inputs:
            vs = b.variables
            if not vs:
                continue
            if len(vs) == 1 and not b.gather:
                v = vs[0]
                if v.shape:
                    np.copyto(d[b.port], v.value, casting="unsafe")
                elif b.negate:
                    d[b.port] = not v.value
                else:
                    d[b.port] = v.value
                q[b.port] = v.quality
            else:
                arr = d[b.port]
                worst = Quality.GOOD
                for i, v in enumerate(vs):
                    arr[i] = v.value
                    if v.quality > worst:
                        worst = v.quality
                q[b.port] = worst

    def store_outputs(self, now_s: float) -> None:
        """Copy the block's outputs to the wired variables (end of its call).

        Raises
        ------
        NonFiniteOutputError
            When an output wired to a variable declared finite (a REAL/LREAL with a
            ``min`` or ``max``) holds NaN or an infinity; nothing is copied then.
        """
        d = self.block.__dict__
        for b in self._finite:
            value = d[b.port]
            # A scalar is checked without a numpy call (microseconds on the cycle).
            finite = (math.isfinite(value) if isinstance(value, float)
                      else bool(np.all(np.isfinite(value))))
            if not finite:
                names = ", ".join(v.name for v in b.variables if v.finite)
                raise NonFiniteOutputError(
                    f"block {self.block.name} wrote a non-finite value to output {b.port} "
                    f"({names} is declared finite by its min/max): {value!r}")
        for b in self.outputs:
            vs = b.variables
            if len(vs) == 1 and not b.gather:
                v = vs[0]
                if v.shape:
                    np.copyto(v.value, d[b.port], casting="unsafe")
                else:
                    v.value = d[b.port]
                v.timestamp_s = now_s
            else:
                arr = d[b.port]
                for i, v in enumerate(vs):
                    v.value = arr[i].item()
                    v.timestamp_s = now_s


def _fit(current: Any, constant: Any) -> Any:
    if isinstance(current, np.ndarray):
        out = current.copy()
        out[...] = constant
        return out
    return constant
