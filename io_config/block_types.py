"""Resolve a block ``type:`` from the project to a FunctionBlock class."""

from __future__ import annotations

import importlib

from runtime.function_block import FunctionBlock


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
    module_name, _, class_name = name.partition(":")
    try:
        cls = getattr(importlib.import_module(module_name), class_name)
    except ImportError as err:
        raise ValueError(f"cannot import module {module_name!r}: {err}") from None
    except AttributeError:
        raise ValueError(f"module {module_name!r} has no class {class_name!r}") from None
    if not (isinstance(cls, type) and issubclass(cls, FunctionBlock)):
        raise ValueError(f"{name!r} is not a runtime.function_block.FunctionBlock subclass")
    return cls
