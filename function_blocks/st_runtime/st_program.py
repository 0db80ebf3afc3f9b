"""A PROGRAM compiled from ST: a block whose one instance other POUs name (``prog.var``).

A PROGRAM exists once: other POUs read and write its variables as ``prog.var`` and
call it as ``prog();``. Its instance is the one the project made last (each new
instance records itself on the class), or, when the project made none, one made on
first use, which then holds the program's variables.
"""

from __future__ import annotations

from typing import Any, ClassVar

from function_blocks.st_runtime.st_block import StFunctionBlock


class StProgram(StFunctionBlock):
    """Base class of the classes generated from ST ``PROGRAM``s."""

    st_instance: ClassVar[StProgram | None] = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        type(self).st_instance = self


def program_instance(cls: type[StProgram]) -> StProgram:
    """The instance of PROGRAM class ``cls`` that ``prog.var`` names."""
    inst = cls.st_instance
    if inst is None:
        inst = cls(cls.st_pou)
    return inst
