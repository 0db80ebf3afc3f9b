"""What one declaration gives: its type and initialiser, the value of a constant
initialiser, the names of its variables."""

from __future__ import annotations

from typing import Any

from blark import transform as tf

from io_config.structured_text.construct_names import unsupported
from io_config.structured_text.declarations import TypeResolver
from io_config.structured_text.pointer_code import wrap_indirection
from io_config.structured_text.typed_expr import CONSTANT_NAMES
from io_config.structured_text.types import FbType, StType


def declared_type(init: Any, resolver: TypeResolver, where: Any) -> tuple[StType, Any]:
    """(type, initialiser node) of a declaration's ``init`` part."""
    if isinstance(init, tf.InitializedStructure):
        return resolver.resolve(init.name, where), init
    spec = getattr(init, "spec", None)
    if spec is None:
        raise resolver.ctx.error(unsupported(init, "in a declaration"), where)
    t = wrap_indirection(resolver.resolve(spec, where), getattr(init, "indirection", None))
    params = getattr(spec, "init_parameters", None)
    if isinstance(t, FbType) and params:
        # ``x : FB_X(a, b)``, read by blark as a type with parameters: FB_init's.
        if getattr(init, "value", None) is not None:
            raise resolver.ctx.error("an instance declared with FB_init arguments takes "
                                     "no initial value here", where)
        type_name = getattr(spec.type, "type", spec.type)
        return t, tf.FunctionCall(name=tf.SimpleVariable(name=type_name,
                                                         dereferenced=False),
                                  parameters=list(params), dereferenced=False,
                                  meta=getattr(spec, "meta", None))
    return t, getattr(init, "value", None)


def constant_value(resolver: TypeResolver, t: StType, value: Any, where: Any) -> Any:
    """The value of the constant initialiser ``value`` of type ``t``."""
    code = resolver.init_code(t, value, where)
    try:
        return eval(code, {"__builtins__": {}, **CONSTANT_NAMES})
    except Exception:
        raise resolver.ctx.error("expected a constant value", where) from None


def variable_name(var: Any) -> str:
    """The name of a declared variable (of ``a, b : INT``, each)."""
    if isinstance(var, tf.DeclaredVariable):
        return str(var.variable.name)
    if isinstance(var, tf.SimpleVariable):
        return str(var.name)
    return str(var)
