"""Names qualified by a library namespace (``TcUnit.RUN``): the namespace left out,
as TwinCAT resolves them (a library's POUs are also reachable by their bare names)."""

from __future__ import annotations

import dataclasses
from typing import Any

from blark import transform as tf

from io_config.structured_text.pou_context import PouContext


def unqualified(ctx: PouContext, node: Any) -> Any:
    """``Lib.name...`` with the library namespaces left out (``TcUnit.RUN`` -> ``RUN``,
    ``TcUnit.GVL_Param_TcUnit.X`` -> ``GVL_Param_TcUnit.X``); ``node`` itself when it
    starts with no namespace (or with a variable of the POU of that name)."""
    if not isinstance(node, tf.MultiElementVariable):
        return node
    elements = list(node.elements)
    base = node.name
    while (str(base.name).upper() in ctx.library.namespaces
           and str(base.name).upper() not in ctx.scope and not base.dereferenced
           and elements and isinstance(elements[0], tf.FieldSelector)):
        base, elements = elements[0].field, elements[1:]
    if base is node.name:
        return node
    if not elements:
        return base
    return tf.MultiElementVariable(name=base, dereferenced=node.dereferenced,
                                   elements=elements, meta=node.meta)


def unqualified_call(ctx: PouContext, node: Any) -> Any:
    """A call node whose POU name has its library namespaces left out."""
    name = unqualified(ctx, node.name)
    return node if name is node.name else dataclasses.replace(node, name=name)
