"""FB instances as values, as TwinCAT 3 has them (issue 23, what the real TcUnit uses):
an instance inside a FUNCTION, an instance assigned to another (its memory copied), an
instance as a METHOD's result, ``REF=`` to a METHOD's ``REFERENCE TO`` result, an
interface variable initialised with an instance, ``FB_init`` arguments in a declaration,
a local variable of an instance read from outside; and the system types TcUnit
declares its fields with (``__SYSTEM.TYPE_CLASS``, ``IBaseLibrary.TypeClass``, ``BIT``),
``MEMCPY`` with Tc2_System's formal inputs. Semantics from Beckhoff Infosys (TwinCAT 3
PLC: "Function block", "Local Variables - VAR", "FB_init, FB_reinit, FB_exit",
"Interface", "Reference"; Tc2_System: MEMCPY)."""

from __future__ import annotations

import textwrap

import pytest

from io_config.structured_text.errors import StCompileError
from runtime.function_block import CycleContext, FunctionBlock
from tests.st_helpers import library

ITEM = """
FUNCTION_BLOCK FB_Item
VAR_INPUT n : INT; END_VAR
VAR tag : STRING; counts : ARRAY[1..2] OF INT; timer : TON; END_VAR
END_FUNCTION_BLOCK
METHOD Label : STRING
Label := tag;
END_METHOD
METHOD SetLabel
VAR_INPUT s : STRING; END_VAR
tag := s;
counts[2] := counts[2] + 1;
END_METHOD
METHOD Count : INT
Count := counts[2];
END_METHOD
"""


def _issues(text: str) -> list[str]:
    with pytest.raises(StCompileError) as info:
        library(textwrap.dedent(text))
    return [str(i) for i in info.value.issues]


def _run(text: str, name: str = "FB_T") -> FunctionBlock:
    block = library(textwrap.dedent(text)).block(name)("t")
    block.call(CycleContext())
    return block


def _v(block: FunctionBlock, name: str) -> object:
    return block.__dict__[f"_v_{name.upper()}"]


def test_an_instance_in_a_function_is_new_at_every_call() -> None:
    """A FUNCTION's VAR are initialised at each call, an FB instance among them: a
    counter inside it counts 1 each time; a VAR_IN_OUT instance is the caller's."""
    b = _run("""
    FUNCTION F_Once : INT
    VAR c : CTU; END_VAR
    c(CU := TRUE, PV := 10);
    F_Once := c.CV;
    END_FUNCTION
    FUNCTION F_Count : INT
    VAR_IN_OUT c : CTU; END_VAR
    c(CU := NOT c.CU, PV := 10);
    F_Count := c.CV;
    END_FUNCTION
    FUNCTION_BLOCK FB_T
    VAR a : INT; b : INT; kept : CTU; k1 : INT; k2 : INT; END_VAR
    a := F_Once();
    b := F_Once();
    k1 := F_Count(kept);
    k2 := F_Count(kept);
    k2 := F_Count(kept);
    END_FUNCTION_BLOCK
    """)
    assert (_v(b, "a"), _v(b, "b")) == (1, 1)
    assert (_v(b, "k1"), _v(b, "k2")) == (1, 2)  # rising edges on calls 1 and 3


def test_assigning_an_instance_copies_it_and_a_method_may_return_one() -> None:
    """``copy := ByPosition(2)``: the method's result is a new instance that it assigns
    ``items[2]`` to; the caller's instance gets a copy, which then changes alone."""
    b = _run(ITEM + """
    FUNCTION_BLOCK FB_T
    VAR
        items : ARRAY[1..3] OF FB_Item;
        copy : FB_Item;
        got : STRING; count : INT; n : INT; after : STRING; count_after : INT;
    END_VAR
    items[2].SetLabel('two');
    items[2](n := 5);
    copy := ByPosition(2);
    got := copy.Label();
    count := copy.Count();
    n := copy.n;
    copy.SetLabel('changed');
    after := items[2].Label();
    count_after := items[2].Count();
    END_FUNCTION_BLOCK
    METHOD ByPosition : FB_Item
    VAR_INPUT k : INT; END_VAR
    ByPosition := items[k];
    END_METHOD
    """)
    assert (_v(b, "got"), _v(b, "count"), _v(b, "n")) == ("two", 1, 5)
    assert (_v(b, "after"), _v(b, "count_after")) == ("two", 1)


def test_an_instance_is_assigned_only_one_of_its_own_type() -> None:
    assert _issues(ITEM + """
    FUNCTION_BLOCK FB_T
    VAR a : FB_Item; t : TON; END_VAR
    a := t;
    END_FUNCTION_BLOCK
    """) == ["test.st:20:5: type mismatch in assignment: expected an instance of FB_Item, "
             "found TON"]


def test_ref_assignment_to_a_method_result_and_to_an_array_element() -> None:
    """``r REF= Find(2)``: the reference names the instance the method referred to;
    writing through it changes ``items[2]`` (as ``r REF= items[2]`` does)."""
    b = _run(ITEM + """
    FUNCTION_BLOCK FB_T
    VAR
        items : ARRAY[1..3] OF FB_Item;
        r : REFERENCE TO FB_Item;
        direct : REFERENCE TO FB_Item;
        got : STRING; other : STRING;
    END_VAR
    r REF= Find(2);
    r.SetLabel('through the reference');
    got := items[2].Label();
    direct REF= items[3];
    direct.SetLabel('three');
    other := items[3].Label();
    END_FUNCTION_BLOCK
    METHOD Find : REFERENCE TO FB_Item
    VAR_INPUT k : INT; END_VAR
    Find REF= items[k];
    END_METHOD
    """)
    assert _v(b, "got") == "through the reference"
    assert _v(b, "other") == "three"


def test_interface_initialised_with_an_instance_and_fb_init_arguments() -> None:
    """``logger : FB_Logger(store);`` gives FB_init its third input (after
    bInitRetains, bInCopyCode); ``sink : I_Sink := logger;`` holds that instance, even
    declared before it. A cold start calls FB_init again with the same argument."""
    text = """
    INTERFACE I_Sink
    METHOD Put : INT
    VAR_INPUT s : STRING; END_VAR
    END_METHOD
    END_INTERFACE
    FUNCTION_BLOCK FB_Store IMPLEMENTS I_Sink
    VAR last : STRING; puts : INT; END_VAR
    END_FUNCTION_BLOCK
    METHOD Put : INT
    VAR_INPUT s : STRING; END_VAR
    last := s;
    puts := puts + 1;
    Put := puts;
    END_METHOD
    FUNCTION_BLOCK FB_Logger IMPLEMENTS I_Sink
    VAR target : I_Sink; inits : INT; END_VAR
    END_FUNCTION_BLOCK
    METHOD FB_init : BOOL
    VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; iTarget : I_Sink; END_VAR
    target := iTarget;
    inits := inits + 1;
    END_METHOD
    METHOD Put : INT
    VAR_INPUT s : STRING; END_VAR
    Put := target.Put(CONCAT('log: ', s));
    END_METHOD
    FUNCTION_BLOCK FB_T
    VAR
        sink : I_Sink := logger;
        store : FB_Store;
        logger : FB_Logger(store);
        named : FB_Logger(iTarget := store);
        n : INT; m : INT;
    END_VAR
    n := sink.Put('a');
    m := named.Put('b');
    END_FUNCTION_BLOCK
    """
    b = _run(text)
    store = _v(b, "store")
    assert (_v(b, "n"), _v(b, "m")) == (1, 2)
    assert store.__dict__["_v_LAST"] == "log: b"  # type: ignore[attr-defined]
    logger = _v(b, "logger")
    logger.reset()  # type: ignore[attr-defined]
    assert logger.__dict__["_v_TARGET"] is store  # type: ignore[attr-defined]
    assert logger.__dict__["_v_INITS"] == 1  # type: ignore[attr-defined]


def test_fb_init_arguments_are_checked() -> None:
    assert _issues("""
    FUNCTION_BLOCK FB_A
    VAR k : INT; END_VAR
    END_FUNCTION_BLOCK
    METHOD FB_init : BOOL
    VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; iK : INT; END_VAR
    k := iK;
    END_METHOD
    FUNCTION_BLOCK FB_T
    VAR a : FB_A(1, 2); b : FB_A(nope := 1); END_VAR
    END_FUNCTION_BLOCK
    """) == ["test.st:10:9: FB_init of FB_A takes 1 argument(s), found 2",
             "test.st:10:25: FB_init of FB_A has no input 'nope'"]


def test_a_local_variable_of_an_instance_is_read_from_outside_never_written() -> None:
    """Beckhoff Infosys, "Local Variables - VAR": read access from outside through the
    instance path is possible, write access is a compile error."""
    b = _run(ITEM + """
    FUNCTION_BLOCK FB_T
    VAR it : FB_Item; p : POINTER TO FB_Item; seen : STRING; via : INT; END_VAR
    it.SetLabel('x');
    seen := it.tag;
    p := ADR(it);
    via := p^.counts[2];
    END_FUNCTION_BLOCK
    """)
    assert (_v(b, "seen"), _v(b, "via")) == ("x", 1)
    assert _issues(ITEM + """
    FUNCTION_BLOCK FB_T
    VAR it : FB_Item; END_VAR
    it.tag := 'y';
    END_FUNCTION_BLOCK
    """) == ["test.st:20:7: cannot assign to 'tag' of an instance of FB_Item: its local "
             "variables can be read from outside, not written"]


def test_type_class_names_bit_and_memcpy_formal_inputs() -> None:
    """``__SYSTEM.TYPE_CLASS`` and CODESYS's ``IBaseLibrary.TypeClass`` are one
    enumeration (TYPE_BOOL 0, TYPE_BIT 1, ... TYPE_INT 7); a BIT member is a BOOL;
    ``MEMCPY(destAddr := ..., srcAddr := ..., n := ...)`` as Tc2_System declares it."""
    b = _run("""
    TYPE ST_Seen :
    STRUCT
        cls : IBaseLibrary.TypeClass;
        flag : BIT;
    END_STRUCT
    END_TYPE
    FUNCTION_BLOCK FB_T
    VAR
        seen : ST_Seen; sys : __SYSTEM.TYPE_CLASS; same : BOOL; code : UDINT;
        a : DINT := 1234; b : DINT;
    END_VAR
    seen.cls := IBaseLibrary.TypeClass.TYPE_INT;
    sys := seen.cls;
    same := sys = __SYSTEM.TYPE_CLASS.TYPE_INT;
    code := sys;
    seen.flag := TRUE;
    MEMCPY(destAddr := ADR(b), srcAddr := ADR(a), n := SIZEOF(a));
    END_FUNCTION_BLOCK
    """)
    assert (_v(b, "same"), _v(b, "code"), _v(b, "b")) == (True, 7, 1234)
    assert _issues("""
    FUNCTION_BLOCK FB_T
    VAR a : DINT; END_VAR
    MEMCPY(dest := ADR(a), srcAddr := ADR(a), n := 4);
    END_FUNCTION_BLOCK
    """) == ["test.st:4:1: MEMCPY has no input 'DEST' (its inputs: DESTADDR, SRCADDR, N)"]


def test_copying_an_instance_keeps_pointers_into_it_and_copies_python_blocks() -> None:
    """After ``a := b`` a pointer taken to ``a`` still points to ``a``, which holds
    ``b``'s values (the copy is made in place); the TON inside is copied, not shared."""
    b = _run("""
    FUNCTION_BLOCK FB_Box
    VAR_INPUT go : BOOL; END_VAR
    VAR vals : ARRAY[1..2] OF INT; t : TON; END_VAR
    t(IN := go, PT := T#1S);
    END_FUNCTION_BLOCK
    METHOD Fill
    VAR_INPUT v : INT; END_VAR
    vals[1] := v;
    END_METHOD
    METHOD First : INT
    First := vals[1];
    END_METHOD
    FUNCTION_BLOCK FB_T
    VAR a : FB_Box; b : FB_Box; p : POINTER TO FB_Box; seen : INT; END_VAR
    p := ADR(a);
    b(go := TRUE);
    b.Fill(9);
    a := b;
    seen := p^.First();
    END_FUNCTION_BLOCK
    """)
    assert _v(b, "seen") == 9
    assert _v(b, "a") is not _v(b, "b")
    timers = [_v(b, n).__dict__["_v_T"] for n in ("a", "b")]  # type: ignore[attr-defined]
    assert timers[0] is not timers[1] and timers[0].__dict__["IN"] is True
