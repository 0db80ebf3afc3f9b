"""Resolve a block ``type:`` from the project to a FunctionBlock class."""

from __future__ import annotations

from runtime.function_block import FunctionBlock
from runtime.import_path import import_attribute


def resolve_block_type(name: str) -> type[FunctionBlock]:
    """An IEC standard block name (``TON``) or ``package.module:ClassName``.

    Raises
    ------
    ValueError
        Saying what was expected and what was found.
    """
    from function_blocks.standard import STANDARD_BLOCKS

    if name in STANDARD_BLOCKS:
        return STANDARD_BLOCKS[name]
    if ":" not in name:
        known = ", ".join(sorted(STANDARD_BLOCKS))
        raise ValueError(f"expected a standard block ({known}) or 'package.module:ClassName', "
                         f"found {name!r}")
    cls = import_attribute(name)
    if not (isinstance(cls, type) and issubclass(cls, FunctionBlock)):
        raise ValueError(f"{name!r} is not a runtime.function_block.FunctionBlock subclass")
    return cls
