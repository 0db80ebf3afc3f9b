"""Structured Text front end: IEC 61131-3 POUs parsed with blark and compiled to Python.

``st_library.load_library`` reads ``.st`` files and returns their FUNCTION_BLOCKs as
:class:`~runtime.function_block.FunctionBlock` subclasses; ``plc st show`` prints the
generated Python of one POU.
"""
