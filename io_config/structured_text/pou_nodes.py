"""The POUs pass 1 finds: each parsed POU with its file and kind, and a METHOD seen as
a POU of its own (for its variables)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from io_config.structured_text.methods import MethodNode


@dataclass
class PouNode:
    """One parsed POU and where it comes from (``kind``: FUNCTION_BLOCK, also for a
    PROGRAM, or FUNCTION)."""

    node: Any
    file: str
    kind: str
    name: str


@dataclass
class MethodDeclarations:
    """A stand-in POU node for the variables of a METHOD: its sections."""

    declarations: list[Any]
    meta: Any = None


def method_pou(method: MethodNode) -> PouNode:
    """A METHOD as a POU of its own, for its variables."""
    return PouNode(MethodDeclarations(list(method.node.declarations), method.node.meta),
                   method.file, "METHOD", f"{method.owner}_{method.name}")
