"""PROPERTYs of a FUNCTION_BLOCK (IEC 61131-3 3rd edition, as TwinCAT has them).

A property is a pair of methods under one name: its ``GET`` returns the value (the
property's name is its result variable), its ``SET`` takes the value (the property's
name is its one input). ``x := fb.P`` calls the GET, ``fb.P := v`` the SET; inside the
block ``P`` and ``THIS^.P`` do the same. A property without SET cannot be assigned, one
without GET cannot be read; each accessor has the property's access specifier unless it
writes its own. A property is not a variable: it cannot be passed to a VAR_IN_OUT, and a
part of it (``fb.P.x``, ``fb.P.3``) cannot be assigned (the GET gives a copy).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from io_config.structured_text.interfaces import instance_code, owner_name
from io_config.structured_text.methods import THIS_CODE, check_access
from io_config.structured_text.pou_context import PouContext
from io_config.structured_text.symbols import PropertySig
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import FbType, InterfaceType

#: The accessor methods of property ``P``: ``p_get_P(self, ctx)``, ``p_set_P(self, ctx,
#: value)``.
ACCESSOR_ATTR = {"GET": "p_get_{}", "SET": "p_set_{}"}


def property_of(ctx: PouContext, fb: FbType | InterfaceType, name: str
                ) -> PropertySig | None:
    """The PROPERTY ``name`` of a block or interface, None when it has none."""
    return ctx.library.properties.get(fb.name.upper(), {}).get(name.upper())


def property_expr(ctx: PouContext, inst: Expr, name: str, lvalue: bool,
                  where: Any) -> Expr | None:
    """``inst.P`` (``P`` inside the block): a call of its GET, or as an l-value a store
    through its SET; None when the instance has no property ``name``.

    Raises
    ------
    StSemanticError
        For a property that cannot be read, or an accessor its access forbids here.
    """
    fb = inst.type
    assert isinstance(fb, (FbType, InterfaceType))
    prop = property_of(ctx, fb, name)
    if prop is None:
        return None
    owner = owner_name(ctx.library, prop.owner)
    code = instance_code(inst)  # through an interface: the instance it holds
    get_code = f"{code}.{prop.get.attr}(ctx)" if prop.get is not None else "None"
    if not lvalue:
        if prop.get is None:
            raise ctx.error(f"the PROPERTY {owner}.{prop.name} has no GET: it cannot be "
                            "read", where)
        check_access(ctx, prop.get, where, "PROPERTY")
        return Expr(get_code, prop.type)
    if prop.set is None:
        return Expr(get_code, prop.type, readonly=f"the PROPERTY {owner}.{prop.name} has "
                    "no SET: it cannot be assigned")
    check_access(ctx, prop.set, where, "PROPERTY")
    return Expr(get_code, prop.type, setter=f"{code}.{prop.set.attr}")


def this_property(ctx: PouContext, name: str, lvalue: bool, where: Any) -> Expr | None:
    """The bare name ``P`` of a property of the block being compiled (None when the
    block has none of that name)."""
    if ctx.this is None:
        return None
    return property_expr(ctx, Expr(THIS_CODE, ctx.this), name, lvalue, where)


def after_property(e: Expr) -> Expr:
    """``e``, a selection from a property (``fb.P.x``, ``fb.P[1]``, ``fb.P.3``), as an
    l-value: nothing to store in (the GET gives a copy)."""
    return dataclasses.replace(e, setter="", part=None, readonly="cannot assign to a "
                               "part of a PROPERTY: assign the whole property")
