"""The ST grammar: blark's ``iec.lark`` with the IEC 61131-3 constructs it lacks.

The grammar text is blark's installed one, read when the parser is first built, with
lark's own composition directives appended (``%extend`` adds alternatives to a rule,
``%override`` replaces one), so nothing of blark is copied here and a newer blark brings
its fixes along. The additions, each from IEC 61131-3 3rd edition:

* ``**``: exponentiation, between the unary operators and ``* / MOD`` (table 71),
  left to right like every binary operator.
* Partial access ``v.%X3``, ``v.%B1``, ``v.%W0``, ``v.%D1``, ``v.%L0`` (table 17).
* ``E#Value``: an enumeration value with its type, in expressions (blark has it only in
  CASE labels and initialisers).
* ``VAR_TEMP`` sections in a FUNCTION.
* METHODs and PROPERTYs declared inside their ``FUNCTION_BLOCK``, ``PROGRAM`` or
  ``INTERFACE`` (the 3rd edition's form, RuSTy's and CODESYS's text), before the body;
  :func:`~io_config.structured_text.grammar_nodes.transform` moves them after their
  POU, where TwinCAT's export writes them, so the compiler sees one form.
* ``&``, the other spelling of ``AND`` (table 71).
* ``ARRAY[1..n] OF UINT(1..m)``: an array of a subrange type (blark reads the element
  type as a call).
* A constant expression as a CASE label (``2 * c:``, ``c1 + c2:``; the 3rd edition's
  ``Case_List_Elem : Subrange | Constant_Expr``), a sum or a product of constants.
* ``REAL#10``, ``LREAL#-3``: a typed real literal written as an integer (blark wants a
  decimal point or an exponent after ``REAL#``); its value is the integer's.
* ``AND(...)``, ``OR(...)``, ``XOR(...)``, ``NOT(...)``, ``MOD(...)``: the operators
  written as functions (their names are keywords, so blark's ``function_call`` misses
  them).
* ``STRING#'...'``, ``WSTRING#"..."``, ``CHAR#'a'``, ``WCHAR#"a"`` (table 6) and the
  escapes ``$'`` and ``$"`` in either kind of string, hex digits in either case.
* ``LTIME#1s2ms3us4ns``: an LTIME's units below the second in sequence (blark ends an
  LTIME at its milliseconds, so TwinCAT's ``LTIME#1000d15h23m12s34ms2us44ns`` was a
  syntax error).
* A ``PROPERTY`` with its accessors in one text, ``PROPERTY P : INT GET ... END_GET
  SET ... END_SET END_PROPERTY`` (TwinCAT keeps ``Get`` and ``Set`` as separate XML
  elements and has no plain-text form; this is the form RuSTy reads), each accessor
  with its own access specifier, declarations and body.

The new nodes are built by :mod:`~io_config.structured_text.grammar_nodes`.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import blark
import lark
from blark.parse import BlarkStartingRule

from io_config.structured_text import grammar_nodes

#: Type names that prefix a literal (``BOOL#TRUE``, ``T#1s``, ``STRING#'a'``): not an
#: enumeration type in ``E#Value``.
_LITERAL_PREFIXES = (
    "BOOL", "SINT", "INT", "DINT", "LINT", "USINT", "UINT", "UDINT", "ULINT", "BYTE",
    "WORD", "DWORD", "LWORD", "REAL", "LREAL", "TIME", "LTIME", "T", "LT", "DATE", "LDATE",
    "D", "TIME_OF_DAY", "LTIME_OF_DAY", "TOD", "LTOD", "DATE_AND_TIME", "LDATE_AND_TIME",
    "DT", "LDT", "STRING", "WSTRING", "CHAR", "WCHAR",
)

EXTENSIONS = r"""
// -- additions of io_config/structured_text/grammar.py --------------------------------

// ** binds tighter than * / MOD and less than the unary operators (IEC 61131-3 table 71).
%override expression_term: exponent_expression ( MULTIPLY_OPERATOR exponent_expression )*
?exponent_expression: unary_expression ( EXPONENT_OPERATOR unary_expression )*
EXPONENT_OPERATOR: "**"

// Partial access of a bit string: .%X<bit>, .%B<byte>, .%W<word>, .%D<dword>, .%L<lword>.
%override multi_element_variable: variable_name _element_selector+
_element_selector: subscript_list | field_selector | partial_access
partial_access: "." PARTIAL_ACCESS_SELECTOR
PARTIAL_ACCESS_SELECTOR: /%[XBWDL][0-9]+\b/i

// E#Value in expressions; a literal's type prefix (BOOL#TRUE) is not an enumeration.
%extend primary_expression: typed_enumerated_value | operator_function_call
typed_enumerated_value: TYPED_ENUMERATED_VALUE
TYPED_ENUMERATED_VALUE: /\b(?!(?:LITERAL_PREFIXES)#)<NAME>#<NAME>\b/i

// The operators whose names are keywords, called as functions; NOT(IN := x) is the call,
// not NOT applied to the parenthesised assignment expression blark also allows.
operator_function_call.2: OPERATOR_FUNCTION_NAME "(" param_assignment ( "," param_assignment )* ")"
OPERATOR_FUNCTION_NAME: /\b(?:AND|OR|XOR|NOT|MOD)(?=\s*\()/i

// PROPERTY P : T  GET ... END_GET  SET ... END_SET  END_PROPERTY.
%extend _library_element_declaration: property_with_accessors
property_with_accessors: _PROPERTY [ access_specifier ] DOTTED_IDENTIFIER _property_type _accessors
_property_type: ":" property_return_type ";"*
_accessors: property_accessor+ _END_PROPERTY ";"*
property_accessor: PROPERTY_ACCESSOR [ access_specifier ] ";"* _accessor_body
_accessor_body: property_var_declaration* [ function_block_body ] PROPERTY_ACCESSOR_END ";"*
PROPERTY_ACCESSOR: /\b(?:GET|SET)\b/i
PROPERTY_ACCESSOR_END: /\bEND_(?:GET|SET)\b/i

// METHODs and PROPERTYs inside their FUNCTION_BLOCK, PROGRAM or INTERFACE (before the body).
%override function_block_type_declaration: FUNCTION_BLOCK _fb_head _fb_members _fb_tail
_fb_head: [ access_specifier ] derived_function_block_name [ extends ] [ implements ]
_fb_members: ( fb_var_declaration | _nested_member )*
_fb_tail: [ function_block_body ] END_FUNCTION_BLOCK ";"*
%override program_declaration: _PROGRAM program_type_name program_var_declarations _prg_tail
_prg_tail: _nested_member* [ function_block_body ] _END_PROGRAM ";"*
%override interface_declaration: _INTERFACE IDENTIFIER [ extends ] _itf_vars _itf_tail
_itf_vars: interface_var_declaration*
_itf_tail: _END_INTERFACE? ";"* | _nested_member+ _END_INTERFACE ";"*
_nested_member: function_block_method_declaration
              | function_block_property_declaration
              | property_with_accessors

// VAR_TEMP in a FUNCTION.
%extend function_var_block: temp_var_decls

// ARRAY[...] OF UINT(1..n): an array of a subrange type.
%extend _array_spec_type: array_element_subrange
array_element_subrange: INTEGER_TYPE_NAME "(" subrange ")" -> subrange_specification

// & is AND (IEC 61131-3 table 71).
%override LOGICAL_AND: _AND | "&"

// A sum or a product of constants as a CASE label (blark's labels are single values).
%extend case_list_element: expression_term ( ADD_OPERATOR expression_term )+ -> add_expression
    | exponent_expression ( MULTIPLY_OPERATOR exponent_expression )+ -> expression_term

// REAL#10: a typed real literal written as an integer.
%extend real_literal: REAL_TYPE_NAME "#" /(\+|\-)?[0-9](_?[0-9])*(?![.0-9_eE#])/

// Typed character and string literals.
%extend constant: typed_character_literal
typed_character_literal: CHARACTER_TYPE_PREFIX SINGLE_BYTE_CHARACTER_STRING
                       | CHARACTER_TYPE_PREFIX DOUBLE_BYTE_CHARACTER_STRING
CHARACTER_TYPE_PREFIX: /\b(?:W?STRING|W?CHAR)#/i

// LTIME#1s2ms3us4ns: below the seconds of an LTIME, ms, us and ns follow each other as
// the larger units do (blark stops after ms); TIME keeps its own chain, down to ms.
%override _linterval: ldays | lhours | lminutes | lseconds | lmilliseconds | microseconds
                    | nanoseconds
ldays: FIXED_POINT "d"i -> days | INTEGER "d"i "_"? lhours -> days | INTEGER "d"i -> days
lhours: FIXED_POINT "h"i -> hours | INTEGER "h"i "_"? lminutes -> hours
      | INTEGER "h"i -> hours
lminutes: FIXED_POINT "m"i -> minutes | INTEGER "m"i "_"? lseconds -> minutes
        | INTEGER "m"i -> minutes
lseconds: FIXED_POINT "s"i -> seconds | INTEGER "s"i "_"? lmilliseconds -> seconds
        | INTEGER "s"i -> seconds
lmilliseconds: FIXED_POINT "ms"i -> milliseconds
             | INTEGER "ms"i "_"? microseconds -> milliseconds | INTEGER "ms"i -> milliseconds
%override microseconds: FIXED_POINT "us"i | INTEGER "us"i "_"? nanoseconds | INTEGER "us"i

// $' and $" in both kinds of string; $hh and $hhhh with hex digits in either case.
%override SINGLE_BYTE_CHARACTER: /[^$']/
                               | ESCAPE_CHARACTER
                               | "$'"
                               | "$\""
                               | "$" /[0-9A-Fa-f][0-9A-Fa-f]/
%override DOUBLE_BYTE_CHARACTER: /[^$"]/
                               | ESCAPE_CHARACTER
                               | "$\""
                               | "$'"
                               | "$" /[0-9A-Fa-f][0-9A-Fa-f][0-9A-Fa-f][0-9A-Fa-f]/
""".replace("LITERAL_PREFIXES", "|".join(_LITERAL_PREFIXES)).replace(
    "<NAME>", "[A-Za-z_][A-Za-z0-9_]*")


@functools.cache
def grammar_text() -> str:
    """blark's installed grammar with :data:`EXTENSIONS` appended."""
    installed: str = blark.GRAMMAR_FILENAME.read_text(encoding="utf-8")
    return installed + EXTENSIONS


@functools.cache
def parser() -> lark.Lark:
    """The Earley parser of :func:`grammar_text`, built once per process (about a second)
    with the options blark's own parser has, so that blark's transformer reads its trees."""
    return lark.Lark(
        grammar_text(),
        parser="earley",
        maybe_placeholders=True,
        propagate_positions=True,
        start=[rule.name for rule in BlarkStartingRule],
    )


@functools.cache
def digest() -> str:
    """A key of everything a parse depends on: blark's version, the grammar text and the
    code that builds the new nodes (a change of either invalidates cached parses)."""
    h = hashlib.sha256()
    for part in (str(blark.__version__).encode(), grammar_text().encode(),
                 Path(grammar_nodes.__file__).read_bytes()):
        h.update(part)
        h.update(b"\0")
    return h.hexdigest()
