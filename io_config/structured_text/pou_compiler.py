"""The ST compiler of a set of parsed sources, as its passes: parse
(:mod:`~io_config.structured_text.source`), index the symbols and resolve the types
(:mod:`~io_config.structured_text.symbol_index`), compile and check the bodies while
generating Python (:mod:`~io_config.structured_text.code_generation`, with
:mod:`~io_config.structured_text.statements` and
:mod:`~io_config.structured_text.expressions`); :mod:`~io_config.structured_text.st_library`
assembles and loads the module.
"""

from __future__ import annotations

from io_config.structured_text.code_generation import CodeGenerator, PouCode
from io_config.structured_text.errors import StDiagnostics
from io_config.structured_text.source import StSource
from io_config.structured_text.symbol_index import SymbolIndex


class LibraryCompiler:
    """Compiles all POUs of a set of parsed sources into one Python module text.

    Attributes
    ----------
    library
        The symbols (pass 1).
    python_functions
        FUNCTIONs supplied in Python: generated name -> ``module:function``.
    codes
        The generated code of each STRUCT, POU and the globals (pass 2), in module order.
    std_used
        The standard function blocks the code instantiates.
    """

    def __init__(self, sources: list[StSource], diag: StDiagnostics) -> None:
        self.index = SymbolIndex(sources, diag)
        self.generator = CodeGenerator(self.index)
        self.library = self.index.library
        self.python_functions = self.index.python_functions
        self.codes: list[PouCode] = self.generator.codes
        self.std_used = self.generator.std_used

    def collect(self) -> None:
        """Pass 1: register every type, constant, FB type and function signature."""
        self.index.collect()

    def compile_all(self) -> None:
        """Pass 2: generate the code of every struct and POU."""
        self.generator.generate()
