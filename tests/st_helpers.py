"""Helpers of the Structured Text tests: compile a snippet, call its block."""

from __future__ import annotations

from typing import Any

from io_config.structured_text.st_library import StLibrary, compile_text
from runtime.function_block import CycleContext, FunctionBlock


def compile_fb(text: str, name: str = "FB_T") -> type[FunctionBlock]:
    """The FunctionBlock class of FUNCTION_BLOCK ``name`` in ``text``."""
    return compile_text(text, "test.st").block(name)


def library(text: str) -> StLibrary:
    """The compiled library of ``text``."""
    return compile_text(text, "test.st")


def run_body(decls: str, body: str, cycles: int = 1, dt_s: float = 0.01,
             **inputs: Any) -> FunctionBlock:
    """Compile ``FUNCTION_BLOCK FB_T decls body``, set ``inputs``, call it ``cycles``
    times on a virtual 10 ms task; return the block."""
    cls = compile_fb(f"FUNCTION_BLOCK FB_T\n{decls}\n{body}\nEND_FUNCTION_BLOCK\n")
    block = cls("t")
    for key, value in inputs.items():
        block.__dict__[key] = value
    for k in range(cycles):
        block.call(CycleContext(now_s=k * dt_s, dt_s=dt_s, cycle=k))
    return block


def out(decls: str, body: str, **inputs: Any) -> Any:
    """Value of the output ``r`` after one call (``decls`` declares the rest)."""
    return run_body(decls, body, **inputs).__dict__["r"]


def platform_scaled_time(ctx: CycleContext, k: float) -> float:
    """A platform function supplied in Python: ``F_Scaled(k)`` in ST (test of the
    ``{attribute 'python' := 'module:function'}`` pragma)."""
    return ctx.now_s * k
