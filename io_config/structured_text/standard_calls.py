"""The IEC standard functions, compiled at their call site for the argument types:
each call goes to its family, type conversions ``X_TO_Y`` (:mod:`conversion_calls`),
the operators as functions (:mod:`operator_calls`), numeric (ABS, SQRT, LN, LOG, EXP,
trigonometry, EXPT: :mod:`numeric_calls`), selection (MIN, MAX, LIMIT, SEL, MUX:
:mod:`selection_calls`), bit shifts and rotations (:mod:`bit_shift_calls`), strings
(:mod:`string_calls`); the task clock's functions are here."""

from __future__ import annotations

from typing import Any

from io_config.structured_text.bit_shift_calls import BitShiftCalls
from io_config.structured_text.conversion_calls import ConversionCalls
from io_config.structured_text.numeric_calls import REAL_FUNCTIONS, NumericCalls
from io_config.structured_text.operator_calls import (
    COMPARISON_FUNCTIONS,
    KEYWORD_FUNCTIONS,
    OPERATOR_FUNCTIONS,
    OperatorCalls,
)
from io_config.structured_text.selection_calls import SelectionCalls
from io_config.structured_text.standard_arguments import OperatorCompiler, StandardFamily
from io_config.structured_text.string_calls import StringCalls
from io_config.structured_text.typed_expr import Expr
from io_config.structured_text.types import TIME, TYPE_ALIASES

#: Names the compiler provides, for "unknown function" checks and the README.
STANDARD_FUNCTIONS = frozenset([
    *REAL_FUNCTIONS, *OPERATOR_FUNCTIONS, *COMPARISON_FUNCTIONS, *KEYWORD_FUNCTIONS, "ABS",
    "EXPT", "ATAN2",
    "MIN", "MAX", "LIMIT", "SEL", "MUX", "MOVE",
    "SHL", "SHR", "ROL", "ROR", "LEN", "WLEN", "LEFT", "RIGHT", "MID", "CONCAT", "FIND",
    "INSERT", "DELETE", "REPLACE", "TRUNC", "ROUND", "ADD_TIME", "SUB_TIME", "MUL_TIME",
    "DIV_TIME", "X_TO_Y conversions", "PLC_TIME", "TIME",
    "PLC_CYCLE_TIME",
])


class StandardCalls(StandardFamily):
    """Compiles calls of standard functions for an :class:`OperatorCompiler`: finds the
    family of the function called (the task clock's functions are its own)."""

    def __init__(self, exprs: OperatorCompiler) -> None:
        super().__init__(exprs)
        self.conversions = ConversionCalls(exprs)
        self.operators = OperatorCalls(exprs)
        self.numeric = NumericCalls(exprs)
        self.families: tuple[StandardFamily, ...] = (
            self, self.conversions, self.operators, self.numeric, SelectionCalls(exprs),
            BitShiftCalls(exprs), StringCalls(exprs))

    def compile(self, key: str, node: Any) -> Expr | None:
        """The call compiled, or None when ``key`` is no standard function."""
        for long_name, short in TYPE_ALIASES.items():
            key = key.replace(long_name, short)
        converted = self.conversions.conversion(key, node)
        if converted is not None:
            return converted
        if key in OPERATOR_FUNCTIONS or key in COMPARISON_FUNCTIONS:
            return self.operators.operator_function(key, node)
        if key in KEYWORD_FUNCTIONS:
            return self.operators.keyword_function(key, node)
        for family in self.families:
            handler = family.handler(key)
            if handler is not None:
                return handler(node)
        if key in REAL_FUNCTIONS:
            return self.numeric.real_function(key, node)
        return None

    def expt(self, a: Expr, b: Expr, node: Any) -> Expr:
        """``a ** b`` (see :meth:`NumericCalls.expt`)."""
        return self.numeric.expt(a, b, node)

    # -- time of the task (the only clock a block has) ------------------------------

    def _f_PLC_TIME(self, node: Any, name: str = "PLC_TIME") -> Expr:
        """``PLC_TIME()``: TIME of the task clock at the start of this cycle."""
        self._args(name, node, 0)
        return Expr("ctx.now_s", TIME)

    def _f_TIME(self, node: Any) -> Expr:
        """CODESYS's ``TIME()``: the PLC's time since start, here the task clock."""
        return self._f_PLC_TIME(node, "TIME")

    def _f_PLC_CYCLE_TIME(self, node: Any) -> Expr:
        """``PLC_CYCLE_TIME()``: the task interval as a TIME."""
        self._args("PLC_CYCLE_TIME", node, 0)
        return Expr("ctx.dt_s", TIME)


#: Names bound in every generated module for the helpers of the standard functions.
RUNTIME_IMPORTS = """\
import math as _math
from function_blocks.st_runtime.characters import (
    code_to_character as _rt_code_to_char, first_character as _rt_first_char,
    to_single_byte as _rt_to_single_byte)
from function_blocks.st_runtime.conversions import (
    bool_to_string as _rt_bool_to_string, f32 as _rt_f32, int_to_f32 as _rt_int_to_f32,
    ms_to_time as _rt_ms_to_time, time_grid as _rt_time_grid, time_ratio as _rt_time_ratio,
    real_to_int as _rt_real_to_int, real_to_string as _rt_real_to_string,
    round_half_away as _rt_round_half_away, string_to_int as _rt_string_to_int,
    string_to_real as _rt_string_to_real, time_to_ms as _rt_time_to_ms,
    time_to_ns as _rt_time_to_ns, ns_to_time as _rt_ns_to_time,
    dt_to_date as _rt_dt_to_date, dt_to_tod as _rt_dt_to_tod,
    time_to_string as _rt_time_to_string, trunc_to_int as _rt_trunc_to_int,
    ltime_to_string as _rt_ltime_to_string, single_to_string as _rt_single_to_string,
    date_to_string as _rt_date_to_string, dt_to_string as _rt_dt_to_string,
    tod_to_string as _rt_tod_to_string)
from function_blocks.st_runtime.integers import (
    idiv as _rt_idiv, imod as _rt_imod, rol as _rt_rol, ror as _rt_ror, sar as _rt_sar,
    shl as _rt_shl, shr as _rt_shr)
from function_blocks.st_runtime.numeric_functions import (
    acos as _rt_acos, asin as _rt_asin, exp as _rt_exp, expt as _rt_expt, limit as _rt_limit,
    ln as _rt_ln, log10 as _rt_log10, mux as _rt_mux, sqrt as _rt_sqrt)
from function_blocks.st_runtime.strings import (
    delete as _rt_delete, find as _rt_find, insert as _rt_insert, left as _rt_left,
    mid as _rt_mid, replace as _rt_replace, right as _rt_right)
from function_blocks.st_runtime.st_block import (
    StFunctionBlock as _StFunctionBlock, out_of_bounds as _rt_oob, index_offset as _rt_index,
    st_error as _rt_st_error, no_instance as _rt_no_instance, init_context as _rt_init_ctx,
    with_init_args as _rt_with_init_args, copy_instance as _rt_copy_instance)
from runtime.function_block import Input as _Input, Output as _Output, Param as _Param
from runtime.iec_types import IecType as _IecType
"""
