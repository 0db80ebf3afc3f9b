"""GVL and library namespaces: ``GVL.var``, ``{attribute 'qualified_only'}`` GVLs,
``Lib.POU`` (types, EXTENDS, calls, ``Lib.GVL.var``), library folders and their
``DefaultNamespace``; ``THIS`` as a pointer to the instance."""

from __future__ import annotations

from pathlib import Path

import pytest

from io_config.structured_text.errors import StCompileError, StDiagnostics
from io_config.structured_text.source import read_source
from io_config.structured_text.st_folders import library_folder, library_namespace
from io_config.structured_text.st_library import compile_sources, load_library, read_st_file
from runtime.function_block import CycleContext


def _gvl(folder: Path, name: str, declaration: str) -> Path:
    path = folder / f"{name}.TcGVL"
    path.write_text('<?xml version="1.0" encoding="utf-8"?>\n<TcPlcObject Version="1.1.0.1">'
                    f'<GVL Name="{name}" Id="{{0}}"><Declaration><![CDATA[{declaration}]]>'
                    "</Declaration></GVL></TcPlcObject>\n", encoding="utf-8")
    return path


def _compile(files: list[Path], text: str, namespaces: dict[Path, str] | None = None
             ) -> object:
    diag = StDiagnostics()
    sources = [read_st_file(str(f), diag) for f in files]
    for src in sources:
        src.namespace = (namespaces or {}).get(Path(src.path), "")
    sources.append(read_source("user.st", diag, text=text))
    return compile_sources(sources, diag)


def test_gvl_names_qualify_their_variables_and_qualified_only_forbids_bare_use(
        tmp_path: Path) -> None:
    q = _gvl(tmp_path, "GVL_Q", "{attribute 'qualified_only'}\nVAR_GLOBAL\n  count : INT := 3;"
             "\n  s : ST_P;\nEND_VAR\nVAR_GLOBAL CONSTANT\n  LIMIT : INT := 10;\nEND_VAR")
    o = _gvl(tmp_path, "GVL_Open", "VAR_GLOBAL\n  total : DINT;\nEND_VAR")
    lib = _compile([q, o], """TYPE ST_P : STRUCT a : INT; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_Main
VAR_OUTPUT out : INT; lim : INT; t : DINT; END_VAR
GVL_Q.count := GVL_Q.count + 1;
GVL_Q.s.a := GVL_Q.LIMIT;
out := GVL_Q.count;
lim := GVL_Q.s.a;
total := total + 1;
GVL_Open.total := GVL_Open.total + 1;
t := total;
END_FUNCTION_BLOCK""")
    fb = lib.block("FB_Main")("m")  # type: ignore[attr-defined]
    fb.call(CycleContext())
    fb.call(CycleContext())
    assert (fb.out, fb.lim, fb.t) == (5, 10, 4)
    with pytest.raises(StCompileError) as err:
        _compile([q], """TYPE ST_P : STRUCT a : INT; END_STRUCT END_TYPE
FUNCTION_BLOCK FB_X
VAR_OUTPUT o : INT; END_VAR
o := count;
o := GVL_Q.nope;
END_FUNCTION_BLOCK""")
    assert err.value.issues == ["user.st:4:6: unknown identifier 'count'",
                                "user.st:5:6: the GVL GVL_Q has no variable 'nope'"]


def test_library_namespace_reaches_its_types_blocks_functions_and_gvls(
        tmp_path: Path) -> None:
    lib_st = tmp_path / "lib.st"
    lib_st.write_text("""FUNCTION_BLOCK FB_Lib
VAR_INPUT i : INT; END_VAR
VAR_OUTPUT o : INT; END_VAR
o := i * 2;
END_FUNCTION_BLOCK
FUNCTION F_Twice : INT
VAR_INPUT x : INT; END_VAR
F_Twice := x * 2;
END_FUNCTION
TYPE ST_L : STRUCT v : INT; END_STRUCT END_TYPE
""", encoding="utf-8")
    gvl = _gvl(tmp_path, "GVL_Param", "{attribute 'qualified_only'}\nVAR_GLOBAL CONSTANT\n"
               "  Gain : INT := 7;\nEND_VAR")
    lib = _compile([lib_st, gvl], """FUNCTION_BLOCK FB_Derived EXTENDS MyLib.FB_Lib
o := i + MyLib.GVL_Param.Gain;
END_FUNCTION_BLOCK
FUNCTION_BLOCK FB_User
VAR b : MyLib.FB_Lib; s : ARRAY[1..2] OF MyLib.ST_L; c : FB_Lib; d : FB_Derived; END_VAR
VAR_OUTPUT o : INT; p : INT; q : INT; r : INT; END_VAR
b(i := MyLib.F_Twice(3));
c(i := F_Twice(x := 1));
d(i := 1);
s[2].v := GVL_Param.Gain;
o := b.o; p := c.o; q := s[2].v; r := d.o;
END_FUNCTION_BLOCK""", {lib_st: "MyLib", gvl: "MyLib"})
    fb = lib.block("FB_User")("u")  # type: ignore[attr-defined]
    fb.call(CycleContext())
    assert (fb.o, fb.p, fb.q, fb.r) == (12, 4, 7, 8)


def test_a_variable_of_the_namespace_name_hides_the_namespace(tmp_path: Path) -> None:
    lib_st = tmp_path / "lib.st"
    lib_st.write_text("TYPE ST_X : STRUCT RUN : INT; END_STRUCT END_TYPE\n", encoding="utf-8")
    lib = _compile([lib_st], """FUNCTION_BLOCK FB_U
VAR Tc : ST_X; END_VAR
VAR_OUTPUT o : INT; END_VAR
Tc.RUN := 5;
o := Tc.RUN;
END_FUNCTION_BLOCK""", {lib_st: "Tc"})
    fb = lib.block("FB_U")("u")  # type: ignore[attr-defined]
    fb.call(CycleContext())
    assert fb.o == 5


def test_this_is_a_pointer_to_the_instance_and_calls_the_derived_body(
        tmp_path: Path) -> None:
    text = """FUNCTION_BLOCK FB_S
VAR_OUTPUT n : INT; END_VAR
n := n + 1;
END_FUNCTION_BLOCK
METHOD FB_init : BOOL
VAR_INPUT bInitRetains : BOOL; bInCopyCode : BOOL; END_VAR
count := count + 1;
suites[count] := THIS;
END_METHOD
FUNCTION_BLOCK FB_D EXTENDS FB_S
n := n + 10;
END_FUNCTION_BLOCK
PROGRAM PRG
VAR s1 : FB_S; s2 : FB_D; i : INT; END_VAR
FOR i := 1 TO count DO
  suites[i]^();
END_FOR
END_PROGRAM
VAR_GLOBAL
count : INT;
suites : ARRAY[1..10] OF POINTER TO FB_S;
END_VAR"""
    lib = _compile([], text)
    prg = lib.block("PRG")("PRG")  # type: ignore[attr-defined]
    prg.call(CycleContext())
    assert (prg.__dict__["_v_S1"].n, prg.__dict__["_v_S2"].n) == (1, 10)


def test_library_folder_namespace_from_plcproj_else_folder_name(tmp_path: Path) -> None:
    plain = tmp_path / "Plain_Lib"
    plain.mkdir()
    (plain / "a.st").write_text("FUNCTION F : INT\nF := 1;\nEND_FUNCTION\n", encoding="utf-8")
    assert library_namespace(plain) == "Plain_Lib"
    proj = tmp_path / "proj"
    (proj / "POUs").mkdir(parents=True)
    (proj / "POUs" / "b.st").write_text("FUNCTION G : INT\nG := 2;\nEND_FUNCTION\n",
                                        encoding="utf-8")
    (proj / "X.plcproj").write_text(
        '<Project xmlns="http://schemas.microsoft.com/developer/msbuild/2003"><PropertyGroup>'
        "<DefaultNamespace>Tools</DefaultNamespace></PropertyGroup></Project>",
        encoding="utf-8")
    folder = library_folder(proj)
    assert folder.namespace == "Tools"
    assert [f.name for f in folder.files] == ["b.st"]
    with pytest.raises(ValueError, match="no ST files"):
        library_folder(_empty(tmp_path))
    user = tmp_path / "u.st"
    user.write_text("FUNCTION H : INT\nH := Tools.G() + Plain_Lib.F();\nEND_FUNCTION\n",
                    encoding="utf-8")
    files = [user, *folder.files, plain / "a.st"]
    lib = load_library(files, {str(folder.files[0]): "Tools", str(plain / "a.st"): "Plain_Lib"})
    assert lib.functions["H"](CycleContext()) == 3


def _empty(tmp_path: Path) -> Path:
    empty = tmp_path / "empty"
    empty.mkdir()
    return empty


def test_qualified_enum_values_as_case_labels_and_arrays_of_a_subrange() -> None:
    from io_config.structured_text.st_library import compile_text

    lib = compile_text("""{attribute 'qualified_only'}
TYPE E_T : (A := 0, B, C); END_TYPE
VAR_GLOBAL CONSTANT
    N : INT := 3;
END_VAR
FUNCTION_BLOCK FB
VAR_INPUT e : E_T; END_VAR
VAR_OUTPUT o : UINT; END_VAR
VAR a : ARRAY[1..N] OF UINT(1..N); END_VAR
CASE e OF
E_T.A: o := 10;
E_T.B, E_T.C: o := a[2];
END_CASE
END_FUNCTION_BLOCK""")
    fb = lib.block("FB")("f")
    fb.e = 2
    fb.call(CycleContext())
    assert fb.o == 1  # an element of a subrange starts at its lower bound


def test_project_st_libraries_give_their_namespace_and_bad_folders_are_yaml_errors(
        tmp_path: Path) -> None:
    from runtime.errors import ConfigError
    from tools.run.project_loading import load

    lib = tmp_path / "libs" / "Counting"
    lib.mkdir(parents=True)
    (lib / "FB_Count.st").write_text("""FUNCTION_BLOCK FB_Count
VAR_INPUT go : BOOL; END_VAR
VAR_OUTPUT n : INT; END_VAR
IF go THEN n := n + 1; END_IF
END_FUNCTION_BLOCK
""", encoding="utf-8")
    (tmp_path / "logic").mkdir()
    (tmp_path / "logic" / "main.st").write_text("""FUNCTION_BLOCK FB_Twice
VAR_INPUT go : BOOL; END_VAR
VAR_OUTPUT n : INT; END_VAR
VAR c : Counting.FB_Count; END_VAR
c(go := go); c(go := go);
n := c.n;
END_FUNCTION_BLOCK
""", encoding="utf-8")
    text = """\
tasks:
  main: {interval_ms: 10}
st_sources: [logic/*.st]
st_libraries: [libs/Counting]
variables:
  go: {type: BOOL}
  n: {type: INT}
blocks:
  twice:
    type: FB_Twice
    inputs: {go: go}
    outputs: {n: n}
"""
    project = tmp_path / "project.yaml"
    project.write_text(text, encoding="utf-8")
    assert load(str(project), []).blocks["twice"].cls.__name__ == "FB_Twice"
    project.write_text(text.replace("libs/Counting", "libs/Nowhere"), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load(str(project), [])
    assert f"{project}:4:16: st_libraries[0]: {tmp_path / 'libs' / 'Nowhere'}: a library " \
        "is a folder, and there is none here" in info.value.issues, info.value.issues
