"""The nodes of the grammar additions (:mod:`~io_config.structured_text.grammar`) and
the transformer that builds them beside blark's.

Where blark has a node for the construct (a binary operation, a function call, an
enumeration value) the addition builds that node, so the compiler sees one shape for
one construct; only partial access and typed character literals are new classes.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, TypeVar

import lark
from blark import transform as tf
from blark.transform import GrammarTransformer


class PartWidth(enum.Enum):
    """The size prefix of a partial access and the bits of the part (IEC 61131-3
    table 17)."""

    X = 1
    B = 8
    W = 16
    D = 32
    L = 64


@dataclass
class PartialAccess:
    """``.%B1``: part ``index`` (counted from the least significant) of ``width``."""

    width: PartWidth
    index: int
    meta: Any = field(default=None, repr=False, compare=False)  # blark's Meta

    def __str__(self) -> str:
        return f".%{self.width.name}{self.index}"


@dataclass
class TypedCharacterLiteral:
    """``STRING#'...'``, ``WSTRING#"..."``, ``CHAR#'a'``, ``WCHAR#"a"``: ``value`` is the
    quoted text as written, ``type_name`` the upper-case prefix."""

    type_name: str
    value: lark.Token
    meta: Any = field(default=None, repr=False, compare=False)  # blark's Meta

    def __str__(self) -> str:
        return f"{self.type_name}#{self.value}"


@dataclass
class PropertyAccessor:
    """The ``GET`` or ``SET`` of a property: ``kind`` is ``GET`` or ``SET``."""

    kind: str
    access: Any  # blark's AccessSpecifier or None
    declarations: list[Any]
    body: Any
    meta: Any = field(default=None, repr=False, compare=False)  # blark's Meta


@dataclass
class PropertyWithAccessors:
    """``PROPERTY [access] name : type`` with its ``GET`` and ``SET`` (either may be
    missing: a read-only or write-only property)."""

    access: Any
    name: lark.Token
    return_type: Any
    get: PropertyAccessor | None
    set: PropertyAccessor | None
    meta: Any = field(default=None, repr=False, compare=False)  # blark's Meta

    def __str__(self) -> str:
        return f"PROPERTY {self.name}"


_Node = TypeVar("_Node")


def _with_meta(node: _Node, meta: lark.tree.Meta) -> _Node:
    node.meta = tf.Meta.from_lark(meta)  # type: ignore[attr-defined]
    return node


class ExtendedTransformer(GrammarTransformer):  # type: ignore[misc]  # blark has no hints
    """blark's transformer with handlers for the rules the grammar adds; lark calls a
    handler with the rule name, the transformed children and the rule's position."""

    def exponent_expression(self, data: str, children: list[Any],
                            meta: lark.tree.Meta) -> Any:
        """``a ** b ** c`` as ``(a ** b) ** c``."""
        node = children[0]
        for k in range(1, len(children), 2):
            node = _with_meta(tf.BinaryOperation(left=node, op=children[k],
                                                 right=children[k + 1]), meta)
        return node

    def partial_access(self, data: str, children: list[Any],
                       meta: lark.tree.Meta) -> PartialAccess:
        """``.%W1``."""
        text = str(children[0])
        return _with_meta(PartialAccess(PartWidth[text[1].upper()], int(text[2:])), meta)

    def typed_enumerated_value(self, data: str, children: list[Any],
                               meta: lark.tree.Meta) -> tf.EnumeratedValue:
        """``E#Value`` as blark's enumeration value (as in a CASE label)."""
        token = children[0]
        type_name, _, name = str(token).partition("#")
        return _with_meta(tf.EnumeratedValue(
            type_name=lark.Token("IDENTIFIER", type_name),
            name=lark.Token("DOTTED_IDENTIFIER", name), value=None), meta)

    def operator_function_call(self, data: str, children: list[Any],
                               meta: lark.tree.Meta) -> tf.FunctionCall:
        """``AND(a, b)`` as a call of the function ``AND``."""
        name, *params = children
        callee = _with_meta(tf.SimpleVariable(
            name=lark.Token("IDENTIFIER", str(name).upper()), dereferenced=False), meta)
        return _with_meta(tf.FunctionCall(name=callee, parameters=list(params),
                                          dereferenced=False), meta)

    def typed_character_literal(self, data: str, children: list[Any],
                                meta: lark.tree.Meta) -> TypedCharacterLiteral:
        """``WCHAR#"a"``."""
        prefix, quoted = children
        return _with_meta(TypedCharacterLiteral(str(prefix)[:-1].upper(), quoted), meta)


    def property_accessor(self, data: str, children: list[Any],
                          meta: lark.tree.Meta) -> PropertyAccessor:
        """``GET [access] declarations body END_GET``."""
        kind, access, *rest = children
        *declarations, body, _end = rest
        return _with_meta(PropertyAccessor(str(kind).upper(), access, list(declarations),
                                           body), meta)

    def property_with_accessors(self, data: str, children: list[Any],
                                meta: lark.tree.Meta) -> PropertyWithAccessors:
        """``PROPERTY P : T GET ... END_GET SET ... END_SET END_PROPERTY``."""
        access, name, return_type, *accessors = children
        found: dict[str, PropertyAccessor] = {}
        for acc in accessors:
            if isinstance(acc, PropertyAccessor):
                found.setdefault(acc.kind, acc)
        return _with_meta(PropertyWithAccessors(access, name, return_type, found.get("GET"),
                                                found.get("SET")), meta)


#: The members a FUNCTION_BLOCK, PROGRAM or INTERFACE may declare inside it (IEC 61131-3
#: 3rd ed.).
_NESTED_MEMBERS = ("function_block_method_declaration", "function_block_property_declaration",
                   "property_with_accessors")


def _members_after_their_pou(tree: lark.Tree[Any]) -> None:
    """Move the methods and properties declared inside a POU to just after it, in order:
    the form TwinCAT's export writes, which the compiler reads (a member that follows a
    POU belongs to it). The nodes keep their positions in the text."""
    out: list[Any] = []
    for child in tree.children:
        out.append(child)
        if isinstance(child, lark.Tree) and child.data in (
                "function_block_type_declaration", "program_declaration",
                "interface_declaration"):
            members = [c for c in child.children
                       if isinstance(c, lark.Tree) and c.data in _NESTED_MEMBERS]
            if members:
                child.children = [c for c in child.children if not any(c is m for m in members)]
                out.extend(members)
    tree.children = out


def transform(result: Any) -> Any:
    """The nodes of a successful :func:`blark.parse_source_code` result (``tree`` set)."""
    if isinstance(result.tree, lark.Tree):
        _members_after_their_pou(result.tree)
    transformer = ExtendedTransformer(comments=list(result.comments or []),
                                      fn=result.filename, source_code=result.source_code)
    return transformer.transform(result.tree, line_map=result.line_map)
