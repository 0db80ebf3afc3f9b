"""What the expression and statement compilers share while compiling one POU."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from io_config.structured_text.errors import StDiagnostics, StSemanticError
from io_config.structured_text.symbols import Library, VarInfo
from io_config.structured_text.types import EnumType, FbType


@dataclass
class PouContext:
    """State of the compilation of one POU.

    Attributes
    ----------
    library
        Types, functions and FB types of every source.
    scope
        The POU's variables by upper-case name.
    file
        ST file, for messages.
    kind
        ``"FUNCTION_BLOCK"``, ``"FUNCTION"`` or ``""`` (initialisers of types).
    used, assigned
        Upper-case names of variables read / written by the body (prologue and
        write-back of the generated ``call``).
    """

    library: Library
    diag: StDiagnostics
    file: str
    name: str = ""
    kind: str = ""
    scope: dict[str, VarInfo] = field(default_factory=dict)
    used: set[str] = field(default_factory=set)
    assigned: set[str] = field(default_factory=set)
    temp_counter: int = 0
    #: Enumerations declared inside the POU (``state : (IDLE, RUN);``): their values
    #: are names of the POU.
    local_enums: list[EnumType] = field(default_factory=list)
    #: The block whose body or METHOD this is (``THIS^``, calls of its own methods).
    this: FbType | None = None
    #: The block's own variables by upper-case name (``THIS^.name``, even when a
    #: method's variable hides the name).
    this_vars: dict[str, VarInfo] = field(default_factory=dict)
    #: Python locals whose address is taken (``ADR``, ``REF=``): the generated function
    #: defines a cell for each (:func:`~io_config.structured_text.pointer_code.cell_lines`).
    cells: set[str] = field(default_factory=set)

    def error(self, message: str, meta: Any = None) -> StSemanticError:
        """An error to raise that aborts the current statement."""
        return StSemanticError(message, meta)

    def report(self, err: StSemanticError, fallback: Any = None) -> None:
        """Record an aborted statement's error at the best position known."""
        line, col = position(err.meta) if err.meta is not None else (0, 0)
        if not line and fallback is not None:
            line, col = position(fallback)
        self.diag.add(self.file, line, col, err.message)

    def temp(self) -> str:
        """A fresh Python temporary name."""
        self.temp_counter += 1
        return f"_t{self.temp_counter}"


def position(node: Any) -> tuple[int, int]:
    """(line, column) of a blark node or lark token, (0, 0) when unknown."""
    meta = getattr(node, "meta", None)
    line = getattr(meta, "line", None) if meta is not None else None
    if line is None:
        line = getattr(node, "line", None)
        col = getattr(node, "column", None)
    else:
        col = getattr(meta, "column", None)
    return int(line or 0), int(col or 0)
