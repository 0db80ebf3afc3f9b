"""What a refused construct is called in ST, and why it is refused, for messages.

The compiler dispatches on blark's node classes; a refusal must name the construct as
an ST programmer writes it (``JMP``, ``VAR_EXTERNAL``, ``a().b()``), not the parser's
class (``JumpStatement``), and say why (``FILE:LINE:COL: jumps (JMP and labels) are
not supported: structured control flow only``).
"""

from __future__ import annotations

from typing import Any

from io_config.structured_text.symbols import Library

_CHAINED = "keep the first call's result (an interface) in a variable and call that"

#: blark class name -> (the construct as written in ST, the reason it is refused).
_CONSTRUCTS: dict[str, tuple[str, str]] = {
    "ChainedFunctionCall": ("a chained call a().b()", _CHAINED),
    "ChainedFunctionCallStatement": ("a chained call a().b()", _CHAINED),
    "LocatedVariableDeclarations": ("a located variable (AT %I, %Q, %M)",
                                    "I/O is wired in the project's YAML, not by address"),
    "IncompleteLocatedVariableDeclarations": ("a located variable (AT %I*, %Q*)",
                                              "I/O is wired in the project's YAML"),
    "DirectVariable": ("a direct address (%IX, %QW, %MD)",
                       "I/O is wired in the project's YAML, not by address"),
    "AccessDeclarations": ("VAR_ACCESS", "access paths are a configuration feature"),
    "JumpStatement": ("JMP", "structured control flow only (IF, CASE, loops, EXIT)"),
    "LabeledStatement": ("a label", "structured control flow only (IF, CASE, loops, "
                         "EXIT)"),
    "EdgeDeclaration": ("R_EDGE / F_EDGE declarations", "use an R_TRIG or F_TRIG"),
}


def unsupported(node: Any, context: str = "") -> str:
    """The message refusing ``node``: what it is in ST and why it is not supported.

    Parameters
    ----------
    node
        The blark node refused.
    context
        Where it was found (``"in expressions"``), for a construct without an entry.
    """
    return unsupported_kind(type(node).__name__, context)


def unsupported_kind(kind: str, context: str = "") -> str:
    """:func:`unsupported` of a node of blark class ``kind``."""
    known = _CONSTRUCTS.get(kind)
    if known is not None:
        construct, reason = known
        return f"{construct} is not supported: {reason}"
    return f"{_words(kind)} is not supported{' ' + context if context else ''}"


#: How an expression node that is not a variable reads in a message.
_EXPRESSIONS: dict[str, str] = {
    "FunctionCall": "the result of a call", "BinaryOperation": "an operation",
    "UnaryOperation": "an operation", "ParenthesizedExpression": "an expression in "
    "parentheses", "BracketedExpression": "an expression",
}


def describe(node: Any) -> str:
    """What an expression node is, in words (``a literal``, ``the result of a call``)."""
    kind = type(node).__name__
    if kind in _EXPRESSIONS:
        return _EXPRESSIONS[kind]
    if kind in ("Integer", "Real", "String", "Boolean", "Duration", "BinaryInteger",
                "OctalInteger", "HexInteger", "BitString", "BinaryBitString",
                "OctalBitString", "HexBitString", "TimeOfDay", "Date", "DateTime"):
        return f"the literal {node}"
    return _words(kind)


def _words(class_name: str) -> str:
    """``ArrayTypeDeclaration`` -> ``an array type declaration`` (a construct without an
    entry above is still named in words)."""
    words: list[str] = []
    for ch in class_name:
        if ch.isupper() and words:
            words.append(" ")
        words.append(ch.lower())
    text = "".join(words)
    return f"{'an' if text[:1] in 'aeiou' else 'a'} {text}"


def unknown_name(library: Library, name: str) -> str:
    """The message for a name that is no variable, constant or enumeration value of the
    POU: what the name is when it names something else."""
    key = name.upper()
    if key in library.broken:
        return f"uses {name}, which does not compile"
    if key in library.functions:
        return f"the FUNCTION {name!r} is used as a variable: call it, {name}(...)"
    if key in library.fb_types:
        return (f"{name!r} is a FUNCTION_BLOCK type, not a variable: declare an instance "
                "and use that")
    if key in library.types:
        return f"{name!r} is a type, not a variable"
    owners = library.enums_with(key)
    if owners and all(e.qualified_only for e in owners):
        return (f"{name!r} is a value of {owners[0].name}, which has {{attribute "
                f"'qualified_only'}}: name it {owners[0].name}.{name}")
    owners = [e for e in owners if not e.qualified_only]
    if len(owners) > 1:
        names = ", ".join(sorted(e.name for e in owners))
        return (f"{name!r} is a value of several enumerations ({names}): qualify it as "
                f"{owners[0].name}.{name}")
    return f"unknown identifier {name!r}"
