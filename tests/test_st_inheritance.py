"""``EXTENDS`` (TwinCAT 3): a derived block has its base's variables, ports, methods and
properties; its body replaces the base's, ``SUPER^()`` runs that; methods are virtual
(the base's body calls the override) and ``SUPER^.M()`` runs the base's; ``ABSTRACT``,
``FINAL`` and ``PROTECTED`` are checked at compile time; a STRUCT extends another."""

from __future__ import annotations

import pytest

from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext
from tests.st_helpers import library

SHAPES = """\
FUNCTION_BLOCK ABSTRACT FB_Base
VAR_INPUT
  k : INT := 1;
END_VAR
VAR_OUTPUT
  q : INT;
  log : INT;
END_VAR
VAR
  n : INT;
END_VAR
n := n + 1;
q := Scale(n) + k;
END_FUNCTION_BLOCK

METHOD Scale : INT
VAR_INPUT x : INT; END_VAR
Scale := x;
END_METHOD

METHOD PROTECTED Note
VAR_INPUT v : INT; END_VAR
log := log * 10 + v;
END_METHOD

METHOD PRIVATE Hidden : INT
Hidden := 1;
END_METHOD

METHOD FINAL Fixed : INT
Fixed := 7;
END_METHOD

METHOD ABSTRACT Kind : INT
END_METHOD

PROPERTY Count : INT
GET
  Count := n;
END_GET
END_PROPERTY

FUNCTION_BLOCK FB_Double EXTENDS FB_Base
VAR
  extra : INT;
END_VAR
SUPER^();
extra := extra + 1;
Note(2);
END_FUNCTION_BLOCK

METHOD Scale : INT
VAR_INPUT x : INT; END_VAR
Scale := 2 * SUPER^.Scale(x);
Note(1);
END_METHOD

METHOD Kind : INT
Kind := 2;
END_METHOD

FUNCTION_BLOCK FB_Own EXTENDS FB_Base
q := 50 + k;
END_FUNCTION_BLOCK

METHOD Kind : INT
Kind := 3;
END_METHOD
"""


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(text)
    return info.value.issues


def test_a_derived_block_runs_its_base_body_and_its_overrides() -> None:
    lib = library(SHAPES + """
PROGRAM MAIN
VAR d : FB_Double; o : FB_Own; r, kd, ko, c, f : INT; END_VAR
d(k := 100);
d(k := 100);
o(k := 1);
r := d.Scale(5);
kd := d.Kind();
ko := o.Kind();
c := d.Count;
f := d.Fixed();
END_PROGRAM
""")
    m = lib.block("MAIN")("m")
    m.call(CycleContext())
    d = m.__dict__
    dd = d["_v_D"].__dict__
    # The base's body (SUPER^()) calls Scale: the override, 2 * the base's Scale.
    assert dd["q"] == 2 * 2 + 100 and dd["_v_N"] == 2 and dd["_v_EXTRA"] == 2
    assert dd["log"] == 12121  # Note(1) in Scale, Note(2) in the body, twice; Scale(5)
    assert (d["_v_R"], d["_v_KD"], d["_v_KO"], d["_v_C"], d["_v_F"]) == (10, 2, 3, 2, 7)
    o = d["_v_O"].__dict__
    assert o["q"] == 51 and o["_v_N"] == 0  # its own body, not the base's
    assert set(lib.block("FB_Double").ports()) == {"k", "q", "log"}


def test_what_inheritance_forbids_is_an_error_at_its_position() -> None:
    issues = _issues(SHAPES + """
FUNCTION_BLOCK FINAL FB_Last EXTENDS FB_Double
n := Hidden();
END_FUNCTION_BLOCK
METHOD Fixed : INT
Fixed := 8;
END_METHOD
METHOD Scale : DINT
VAR_INPUT x : INT; END_VAR
END_METHOD
FUNCTION_BLOCK FB_More EXTENDS FB_Last
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_Lazy EXTENDS FB_Base
VAR k : INT; END_VAR
SUPER^.Kind();
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_Wrong
SUPER^();
END_FUNCTION_BLOCK
METHOD ABSTRACT Never
END_METHOD
FUNCTION_BLOCK FB_Nowhere EXTENDS FB_Missing
END_FUNCTION_BLOCK
TYPE ST_X EXTENDS ST_None : STRUCT a : INT; END_STRUCT END_TYPE
PROGRAM MAIN
VAR b : FB_Base; d : FB_Double; END_VAR
d.Note(1);
END_PROGRAM
""")
    assert issues == [
        "test.st:71:6: the METHOD FB_Base.Hidden is PRIVATE: it can only be called inside "
        "FB_Base",
        "test.st:73:1: METHOD FB_Last.Fixed: FB_Base.Fixed is FINAL: it cannot be "
        "overridden",
        "test.st:76:1: METHOD FB_Last.Scale: it overrides FB_Double.Scale with another "
        "signature (the same inputs, outputs, in-outs and result are needed)",
        "test.st:79:1: FB_More EXTENDS FB_Last: FB_Last is FINAL: no block can extend it",
        "test.st:81:1: FB_Lazy is not ABSTRACT but does not implement the ABSTRACT METHOD "
        "FB_Base.Kind",
        "test.st:82:5: 'k' is declared twice",  # an inherited variable declared again
        "test.st:83:1: SUPER^.Kind: the METHOD FB_Base.Kind is ABSTRACT, it has no body "
        "to call",
        "test.st:85:1: FB_Wrong is not ABSTRACT: its METHOD Never cannot be ABSTRACT",
        "test.st:86:1: SUPER^ in FB_Wrong, which EXTENDS no block",
        "test.st:90:1: FB_Nowhere EXTENDS FB_Missing: there is no FUNCTION_BLOCK "
        "FB_Missing to extend",
        "test.st:92:6: ST_X EXTENDS ST_None: there is no STRUCT ST_None to extend",
        "test.st:94:5: b : FB_Base: FB_Base is ABSTRACT, it has no instances (declare "
        "one of a block that EXTENDS it)",
        "test.st:95:1: the METHOD FB_Base.Note is PROTECTED: it can only be called "
        "inside FB_Base and the blocks that extend it"]


def test_a_struct_extends_another_its_fields_first() -> None:
    m = library("""
TYPE ST_D EXTENDS ST_B : STRUCT b : INT := 4; END_STRUCT END_TYPE
TYPE ST_B : STRUCT a : INT := 3; END_STRUCT END_TYPE
PROGRAM MAIN
VAR d : ST_D := (a := 5); r : INT; END_VAR
d.a := d.a + 10;
r := d.a * 100 + d.b;
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    assert m.__dict__["_v_R"] == 1504
    assert list(m.__dict__["_v_D"].__slots__) == ["f_A", "f_B"]


def test_blocks_that_extend_each_other_are_an_error() -> None:
    assert _issues("FUNCTION_BLOCK FB_A EXTENDS FB_B\nEND_FUNCTION_BLOCK\n"
                   "FUNCTION_BLOCK FB_B EXTENDS FB_A\nEND_FUNCTION_BLOCK\n") == [
        "test.st:1:1: FB_A EXTENDS FB_B: the blocks extend each other in a circle"]


REFS = """\
FUNCTION_BLOCK FB_B
VAR_OUTPUT n : INT; END_VAR
END_FUNCTION_BLOCK
METHOD Bump
n := n + 10;
END_METHOD
FUNCTION_BLOCK FB_D EXTENDS FB_B
END_FUNCTION_BLOCK
METHOD Bump
n := n + 100;
END_METHOD
FUNCTION_BLOCK FB_Other
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_User
VAR_IN_OUT b : FB_B; END_VAR
b.Bump();
END_FUNCTION_BLOCK
METHOD Twice
VAR_IN_OUT t : FB_B; END_VAR
t.Bump();
t.Bump();
END_METHOD
"""


def test_a_derived_instance_passed_as_its_base_runs_its_overrides() -> None:
    m = library(REFS + """
PROGRAM MAIN
VAR u : FB_User; x : FB_B; y : FB_D; END_VAR
u(b := x);
u(b := y);
u.Twice(t := y);
END_PROGRAM
""").block("MAIN")("m")
    m.call(CycleContext())
    assert (m.__dict__["_v_X"].__dict__["n"], m.__dict__["_v_Y"].__dict__["n"]) == (10, 300)


def test_an_instance_of_another_block_is_no_base_instance() -> None:
    assert _issues(REFS + """
PROGRAM MAIN
VAR u : FB_User; o : FB_Other; k : INT; END_VAR
u(b := o);
u.Twice(t := k);
END_PROGRAM
""") == [
        "test.st:26:8: type mismatch for VAR_IN_OUT b: expected an instance of FB_B (or "
        "of a block that EXTENDS it), found FB_Other",
        "test.st:27:14: type mismatch for VAR_IN_OUT T: expected an instance of FB_B (or "
        "of a block that EXTENDS it), found INT"]
