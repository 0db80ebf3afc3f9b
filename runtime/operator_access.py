"""What the world outside the cycle addresses by name: variables and block parameters.

The HMI, OPC UA, the Modbus server and ``plc`` commands name a process-image variable
or a block parameter ``<block>.<param>``. A write is checked when it is asked
(:meth:`OperatorAccess.queue_write`, any thread) and applied by the cycle thread at the
next cycle boundary (:meth:`OperatorAccess.apply_writes`), so nothing outside the cycle
ever touches its data in place.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Iterator
from typing import Any

from runtime.errors import BindingError
from runtime.faults import Fault, Severity
from runtime.function_block import FunctionBlock, Port
from runtime.process_image import ProcessImage


class OperatorAccess:
    """The PLC's variables and block parameters by name, and the queue of writes.

    Parameters
    ----------
    image
        The process image.
    blocks
        Every block instance by name (replaced at an online change: :meth:`rebind`).
    report
        Where a write refused when applied is reported.
    """

    def __init__(self, image: ProcessImage, blocks: dict[str, FunctionBlock],
                 report: Callable[[Fault], None]) -> None:
        self.image = image
        self.blocks = blocks
        self._report = report
        self._writes: collections.deque[tuple[str, Any]] = collections.deque()
        self._scalar_params: list[tuple[str, FunctionBlock, str]] | None = None

    def rebind(self, blocks: dict[str, FunctionBlock]) -> None:
        """The program's new block instances (an online change's switch)."""
        self.blocks = blocks
        self._scalar_params = None

    def param(self, name: str) -> tuple[FunctionBlock, str]:
        """The block and parameter name of ``<block>.<param>``.

        Raises
        ------
        BindingError
            No such block or no such parameter of it.
        """
        bname, _, pname = name.rpartition(".")
        block = self.blocks.get(bname)
        if block is None or pname not in type(block).ports_of("param"):
            raise BindingError(f"unknown variable or parameter {name!r}")
        return block, pname

    def queue_write(self, name: str, value: Any) -> None:
        """Check a write now and queue it for the next cycle boundary (thread-safe).

        Raises
        ------
        BindingError
            Unknown name.
        PermissionError
            Not writable.
        ValueError
            Wrong type or outside the declared limits.
        """
        if name in self.image:
            var = self.image[name]
            if not var.writable:
                raise PermissionError(f"{name} is not writable")
            checked = var.checked_value(value)
        else:
            block, param = self.param(name)
            checked = block.validate_param(param, value)
        self._writes.append((name, checked))

    def apply_writes(self, time_s: float) -> None:
        """Apply the queued writes (cycle thread, at a boundary, PLC time ``time_s``)."""
        writes = self._writes
        while writes:
            name, value = writes.popleft()
            try:
                if name in self.image:
                    self.image[name].set(value, timestamp_s=time_s)
                else:
                    block, param = self.param(name)
                    block.set_param(param, value)
            except ValueError as err:
                # Checked when queued; the block's state moved on since and it refuses
                # now (it keeps its previous value): the write is lost, the PLC runs.
                self._report(Fault(name, "write_refused", f"write of {name} refused when "
                                   f"applied: {err}", Severity.WARNING, time_s))
            except Exception as err:
                self._report(Fault(name, "write_exception", f"applying the write of {name} "
                                   f"raised {type(err).__name__}: {err}", Severity.ERROR,
                                   time_s))

    def check_forceable(self, name: str) -> None:
        """Refuse to force a block parameter (it is written, within its limits).

        Raises
        ------
        BindingError
            ``name`` is a block parameter.
        """
        if name in self.image:
            return
        try:
            self.param(name)
        except BindingError:
            return  # unknown: the force table names it
        raise BindingError(f"{name} is a block parameter: parameters are written "
                           f"(within their limits), not forced")

    def scalar_params(self) -> list[tuple[str, FunctionBlock, str]]:
        """``(<block>.<param>, block, param)`` of every scalar parameter, the ones a
        snapshot holds (cycle thread; made once per program)."""
        params = self._scalar_params
        if params is None:
            params = self._scalar_params = [(key, block, pname) for key, block, pname, _
                                            in _scalar_ports(self.blocks)]
        return params

    def variable_info(self) -> dict[str, dict[str, Any]]:
        """Declared properties of every variable and scalar block parameter."""
        out: dict[str, dict[str, Any]] = {}
        for v in self.image:
            out[v.name] = {
                "type": v.iec_type.value, "shape": list(v.shape), "area": v.area.value,
                "unit": v.unit, "writable": v.writable, "min": v.minimum, "max": v.maximum,
                "description": v.description,
            }
        # Not from the cycle thread's cache: that one belongs to the cycle thread.
        for key, _, _, port in _scalar_ports(self.blocks):
            out[key] = {
                "type": port.iec_type.value, "shape": [], "area": "P",
                "unit": port.unit, "writable": True, "min": port.minimum,
                "max": port.maximum, "description": port.doc,
                "choices": list(port.choices) if port.choices else None,
            }
        return out


def _scalar_ports(blocks: dict[str, FunctionBlock]
                  ) -> Iterator[tuple[str, FunctionBlock, str, Port[Any]]]:
    """``(<block>.<param>, block, param, port)`` of every scalar parameter."""
    for bname, block in blocks.items():
        for pname, port in type(block).ports_of("param").items():
            if port.shape == ():
                yield f"{bname}.{pname}", block, pname, port
