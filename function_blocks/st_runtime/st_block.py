"""Base class of blocks compiled from Structured Text, and their run-time error.

A compiled ``call`` keeps a table from the lines of its generated Python source to the
lines of the ST file; an exception inside it (division by zero, an array index out of
bounds) comes out as :class:`StRuntimeError` naming the ST file and line, so that the
PLC's fault handling can say where the ST program failed.
"""

from __future__ import annotations

import copy
import traceback
from typing import Any, ClassVar

from runtime.errors import PlcError
from runtime.function_block import CycleContext, FunctionBlock


class StRuntimeError(PlcError):
    """An error raised by ST code at run time.

    Attributes
    ----------
    st_file, st_line
        Where in the ST source the failing statement is.
    """

    def __init__(self, message: str, st_file: str, st_line: int) -> None:
        super().__init__(f"{st_file}:{st_line}: {message}")
        self.st_file = st_file
        self.st_line = st_line


class StFunctionBlock(FunctionBlock):
    """A FunctionBlock whose class was generated from an ST ``FUNCTION_BLOCK``.

    Class attributes set by the generator: ``st_file`` (source path), ``st_source``
    (the generated Python text, for ``plc st show``), ``st_pou`` (the POU name) and
    ``st_line`` (line of the declaration).
    """

    st_file: ClassVar[str] = ""
    st_pou: ClassVar[str] = ""
    st_source: ClassVar[str] = ""
    st_line: ClassVar[int] = 0

    def setup(self) -> None:
        """Give every internal variable (VAR, VAR CONSTANT, instances) its initial value."""
        self.st_init()

    def reset(self) -> None:
        """Cold start: the block's ``FB_exit`` (if it has one), then outputs and internal
        state to their initial values and its ``FB_init``."""
        self.st_exit()
        for port in self.ports_of("output").values():
            self.__dict__[port.name] = port.initial_value()
        self.st_init()

    def st_init(self) -> None:
        """Initialise internal variables and call ``FB_init`` (generated)."""

    def st_exit(self) -> None:
        """Call ``FB_exit`` (generated when the block has one)."""


def st_error(err: BaseException, filename: str,
             line_map: dict[int, tuple[str, int]]) -> StRuntimeError:
    """Turn a Python exception raised in generated code into an :class:`StRuntimeError`.

    Parameters
    ----------
    err
        The exception caught in the generated function.
    filename
        The pseudo file name the generated code was compiled under.
    line_map
        Generated line -> (ST file, ST line).
    """
    if isinstance(err, StRuntimeError):
        return err
    st_file, st_line = "<st>", 0
    for frame in traceback.extract_tb(err.__traceback__):
        if frame.filename == filename and frame.lineno in line_map:
            st_file, st_line = line_map[frame.lineno]
    kinds: dict[type[BaseException], str] = {ZeroDivisionError: "division by zero",
                                              IndexError: "index out of bounds"}
    kind = kinds.get(type(err)) or getattr(err, "st_kind", type(err).__name__)
    detail = str(err)
    return StRuntimeError(f"{kind}: {detail}" if detail else kind, st_file, st_line)


def out_of_bounds(index: int, low: int, high: int) -> Any:
    """Raise the error of an array index outside its declared bounds.

    Raises
    ------
    IndexError
        Always; the compiled block turns it into :class:`StRuntimeError`.
    """
    raise IndexError(f"index {index} outside [{low}..{high}]")


def index_offset(index: int, low: int, high: int) -> int:
    """Offset of ``index`` in an array declared ``[low..high]``.

    Raises
    ------
    IndexError
        When the index is outside the bounds.
    """
    if low <= index <= high:
        return index - low
    raise IndexError(f"index {index} outside [{low}..{high}]")


class UnassignedInterface(Exception):
    """A method or property called through an interface variable that holds no
    instance (TwinCAT's page fault, here a block error naming the ST line)."""

    st_kind = "unassigned interface"


def no_instance(interface: str) -> Any:
    """Raise the error of a call through an interface variable that holds no instance.

    Raises
    ------
    UnassignedInterface
        Always; the compiled block turns it into :class:`StRuntimeError`.
    """
    raise UnassignedInterface(f"the {interface} variable holds no instance (it is 0)")


def copy_instance(target: FunctionBlock, source: FunctionBlock) -> None:
    """``a := b`` of two instances of one FB type: TwinCAT copies the instance's memory,
    so every variable of ``b`` is copied into ``a`` (the instances it holds, and arrays
    and structures, are copied element by element; pointers, references and interface
    variables keep pointing where ``b``'s do). A block written in Python (``TON``) has
    its whole state copied."""
    if not any("st_variables" in klass.__dict__ for klass in type(source).__mro__):
        for key, value in source.__dict__.items():
            if key != "name":
                target.__dict__[key] = copy.deepcopy(value)
        return
    for klass in type(source).__mro__:
        embedded = klass.__dict__.get("st_embedded", ())
        for key in klass.__dict__.get("st_variables", ()):
            if key not in source.__dict__:
                continue
            value = source.__dict__[key]
            if key in embedded:
                target.__dict__[key] = _copied(target.__dict__.get(key), value)
            else:
                target.__dict__[key] = value


def _copied(old: Any, value: Any) -> Any:
    """An embedded value copied into ``old``, in place (a pointer into ``old`` stays
    valid): an instance, an array element by element, a struct by its ``assign``."""
    if isinstance(value, FunctionBlock) and type(old) is type(value):
        copy_instance(old, value)
        return old
    if isinstance(value, list) and isinstance(old, list) and len(old) == len(value):
        old[:] = [_copied(o, v) for o, v in zip(old, value, strict=True)]
        return old
    if type(old) is type(value) and callable(getattr(old, "assign", None)):
        old.assign(value)  # a generated STRUCT or UNION class
        return old
    return copy.deepcopy(value)


def with_init_args(block_class: type[StFunctionBlock], name: str,
                   args: tuple[Any, ...]) -> StFunctionBlock:
    """An instance of ``block_class`` whose FB_init gets ``args`` after ``bInitRetains,
    bInCopyCode`` (TwinCAT's ``x : FB_X(a, b);``), at its making and at a cold start."""
    block = block_class.__new__(block_class)
    block.__dict__["st_fb_init_args"] = args  # read by the generated st_init
    block.__init__(name)  # type: ignore[misc]
    return block


def init_context() -> CycleContext:
    """The context of an ``FB_init`` or ``FB_exit`` call: outside any cycle, at time 0
    of the virtual clock."""
    return CycleContext()
