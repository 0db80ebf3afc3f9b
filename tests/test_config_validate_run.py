"""``plc validate`` refuses what ``plc run`` would refuse, without quoting foreign files.

EDS files and their mapped objects, non-finite numbers where a port or variable is
finite, initial and safe values within min/max, parameter files that are not
parameters, and what only building the PLC finds.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from io_config.builder import build_plc
from io_config.project import load_project
from runtime.clock import VirtualClock
from runtime.drivers.canopen.master import CanopenMaster
from runtime.drivers.canopen.object_dictionary import load_eds
from runtime.errors import ConfigError, DriverError
from tools.cli import main

ROOT = Path(__file__).resolve().parents[1]
EDS = ROOT / "io_config" / "eds" / "winch_drive.eds"
HEAD = "tasks:\n  main: {interval_ms: 10}\n"
SECRET = "hunter2-secret-token"


def write(tmp_path: Path, text: str, name: str = "project.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def issues_of(path: Path, overrides: list[str] | None = None) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_project(path, overrides)
    return info.value.issues


def canopen_project(tmp_path: Path, eds: str | Path, extra: str = "") -> Path:
    return write(tmp_path, HEAD + textwrap.dedent(f"""\
        devices:
          can0:
            driver: canopen
            channel: test_validate
            drives:
              w1: {{node_id: 1, eds: '{eds}'{extra}}}
        """))


# -- EDS -------------------------------------------------------------------------------

def _eds_without(*sections: str) -> str:
    text = EDS.read_text()
    for sec in sections:
        text = re.sub(rf"\[{sec}(sub\d+)?\]\n(?:[^\[]*\n)*?(?=\[)", "", text)
    return text


@pytest.mark.parametrize(("content", "suffix", "needle"), [
    (f"root:x:0:0:{SECRET}:/root:/bin/bash\n", "", "expected a file named *.eds"),
    (f"user = admin\npassword = {SECRET}\n", ".eds", "line 1 is not under a [section] header"),
    (f"[FileInfo]\n{SECRET}\n", ".eds", "line(s) 2 are not 'key = value'"),
    (bytes(range(256)) * 4, ".eds", "line 1 is not under a [section] header"),
    (f"[1000]\nParameterName={SECRET}\nObjectType=0x7\nDataType=zz{SECRET}\n", ".eds",
     "not a valid EDS (ValueError while reading its objects)"),
])
def test_a_file_that_is_not_an_eds_is_a_validate_error(tmp_path: Path, content: str | bytes,
                                                       suffix: str, needle: str) -> None:
    eds = tmp_path / f"device{suffix}"
    if isinstance(content, bytes):
        eds.write_bytes(content)
    else:
        eds.write_text(content)
    issues = issues_of(canopen_project(tmp_path, eds))
    assert len(issues) == 1, issues
    assert issues[0].startswith(f"{tmp_path / 'project.yaml'}:8:24: "
                                "devices.can0.drives.w1.eds: node 1: EDS file")
    assert needle in issues[0]
    assert SECRET not in issues[0]


def test_eds_without_a_cia402_object_is_a_validate_error(tmp_path: Path) -> None:
    eds = write(tmp_path, _eds_without("607A"), "no607a.eds")
    issues = issues_of(canopen_project(tmp_path, eds))
    [issue] = issues
    assert issue.startswith(f"{tmp_path / 'project.yaml'}:8:7: devices.can0.drives.w1")
    assert issue.endswith("node 1: object 0x607A is not in the EDS")


def test_mapped_object_missing_from_the_eds_is_a_validate_error(tmp_path: Path) -> None:
    issues = issues_of(canopen_project(tmp_path, EDS, ", rpdo: [0x6040, 0x607A, 0x2001]"))
    [issue] = issues  # located at the mapped object itself
    line = (tmp_path / "project.yaml").read_text().splitlines()[7]
    col = line.index("0x2001") + 1
    assert issue == (f"{tmp_path / 'project.yaml'}:8:{col}: devices.can0.drives.w1.rpdo[2]: "
                     "node 1: object 0x2001 is not in the EDS")


def test_drives_sharing_a_node_id_are_a_validate_error(tmp_path: Path) -> None:
    p = canopen_project(tmp_path, EDS)
    p.write_text(p.read_text() + f"      w2: {{node_id: 1, eds: '{EDS}'}}\n")
    assert any("share node id 1" in i for i in issues_of(p))


def test_good_eds_validates_and_open_would_accept_it(tmp_path: Path) -> None:
    project = load_project(canopen_project(tmp_path, EDS))
    assert CanopenMaster.check_settings(project.devices["can0"].settings) == []


def test_huge_eds_is_refused_unread(tmp_path: Path) -> None:
    big = tmp_path / "big.eds"
    with big.open("w") as f:
        f.truncate(100 << 20)
    with pytest.raises(DriverError, match=r"expected an EDS file of at most 8\.0 MiB"):
        load_eds(big, 1)
    with pytest.raises(DriverError, match="not found"):
        load_eds(tmp_path / "missing.eds", 1)


def test_schema_errors_are_not_repeated_by_the_eds_check(tmp_path: Path) -> None:
    issues = issues_of(canopen_project(tmp_path, tmp_path / "missing.eds"))
    assert len(issues) == 1 and "expected an existing file" in issues[0]


# -- non-finite numbers ---------------------------------------------------------------

LOWPASS = HEAD + textwrap.dedent("""\
    variables:
      x: {type: 'LREAL[3]'}
      y: {type: 'LREAL[3]'}
    blocks:
      f:
        type: function_blocks.filters.lowpass:LowPass
        params: {cutoff_hz: CUTOFF}
        inputs: {x: x}
        outputs: {y: y}
    """)


@pytest.mark.parametrize(("value", "message"), [
    (".nan", "expected a finite number, found nan"),
    (".inf", "expected a finite number, found inf"),
    ("-.inf", "expected a finite number, found -inf"),
])
def test_non_finite_parameter_is_a_validate_error(tmp_path: Path, value: str,
                                                  message: str) -> None:
    p = write(tmp_path, LOWPASS.replace("CUTOFF", value))
    assert issues_of(p) == [f"{p}:9:14: blocks.f.params.cutoff_hz: {message}"]


def test_finite_parameter_still_validates(tmp_path: Path) -> None:
    project = load_project(write(tmp_path, LOWPASS.replace("CUTOFF", "2.5")))
    assert project.blocks["f"].params["cutoff_hz"] == 2.5


def test_non_finite_constant_input_is_a_validate_error(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + textwrap.dedent("""\
        variables:
          a: {type: BOOL}
          q: {type: BOOL, area: output}
        blocks:
          t:
            type: TON
            inputs: {IN: a, PT: .inf}
            outputs: {Q: q}
        """))
    assert issues_of(p) == [f"{p}:9:21: blocks.t.inputs.PT: constant: expected a finite "
                            "number, found inf"]


def test_non_finite_array_element(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + "variables:\n  v: {type: 'LREAL[3]', initial: [0, .nan, 1]}\n")
    assert issues_of(p) == [f"{p}:4:25: variables.v.initial: expected finite numbers, found "
                            "nan at index 1"]


@pytest.mark.parametrize(("spec", "message"), [
    ("{type: LREAL, initial: .nan, min: 0, max: 1}", "initial: expected a finite number, "
                                                     "found nan"),
    ("{type: LREAL, initial: .inf}", "initial: expected a finite number, found inf"),
    ("{type: LREAL, initial: 5, min: 0, max: 1}", "initial: expected a value <= 1, "
                                                  "found 5"),
    ("{type: DINT, initial: -3, min: 0}", "initial: expected a value >= 0, found -3"),
    ("{type: 'LREAL[2]', initial: [0.5, 2], max: 1}", "initial: expected a value <= 1, "
                                                      "found 2"),
    ("{type: LREAL, area: output, safe_value: 9, max: 1}", "safe_value: expected a value <= "
                                                           "1, found 9"),
])
def test_initial_and_safe_value_within_limits(tmp_path: Path, spec: str, message: str) -> None:
    p = write(tmp_path, HEAD + f"variables:\n  v: {spec}\n")
    issues = issues_of(p)
    assert len(issues) == 1 and issues[0].endswith(f"variables.v.{message}"), issues


def test_initial_within_limits_validates(tmp_path: Path) -> None:
    p = write(tmp_path, HEAD + "variables:\n  v: {type: LREAL, initial: 0.5, min: 0, max: 1}\n")
    assert load_project(p).variables["v"].initial == 0.5


# -- files that are not project files --------------------------------------------------

TON = HEAD + textwrap.dedent("""\
    variables:
      a: {type: BOOL}
      q: {type: BOOL, area: output}
    blocks:
      t:
        type: TON
        params_file: PARAMS
        inputs: {IN: a}
        outputs: {Q: q}
    """)


def test_params_file_that_is_not_a_mapping_is_not_quoted(tmp_path: Path) -> None:
    secret = write(tmp_path, f"root:x:0:0:{SECRET}:/root:/bin/bash\n", "passwd")
    p = write(tmp_path, TON.replace("PARAMS", str(secret)))
    issues = issues_of(p)
    assert issues == [f"{p}:9:5: blocks.t.params_file: expected a mapping of parameters in "
                      f"{secret}, found a string"]


def test_etc_passwd_as_params_file_is_not_quoted(tmp_path: Path) -> None:
    passwd = Path("/etc/passwd")
    if not passwd.is_file():
        pytest.skip("no /etc/passwd on this machine")
    issues = issues_of(write(tmp_path, TON.replace("PARAMS", "/etc/passwd")))
    first_line = passwd.read_text().splitlines()[0]
    assert len(issues) == 1
    assert first_line[:10] not in issues[0] and "root:" not in issues[0]


def test_params_file_keys_and_values_are_located_not_quoted(tmp_path: Path) -> None:
    params = write(tmp_path, f"password: {SECRET}\nPT: {SECRET}\n", "params.yaml")
    issues = issues_of(write(tmp_path, TON.replace("PARAMS", str(params))))
    # TON has no parameters (PT is an input): both keys are unknown, neither is named
    assert issues == [
        f"{params}:{line}:1: blocks.t.params_file: unknown parameter of TON; expected one "
        "of: (none)" for line in (1, 2)
    ]


def test_params_file_bad_value_is_located_not_quoted(tmp_path: Path) -> None:
    params = write(tmp_path, f"cutoff_hz: {SECRET}\norder: .nan\n", "params.yaml")
    text = LOWPASS.replace("    params: {cutoff_hz: CUTOFF}\n", f"    params_file: {params}\n")
    issues = issues_of(write(tmp_path, text))
    assert issues == [
        f"{params}:1:1: blocks.f.params_file: expected type LREAL >= 1e-06, found a string",
        f"{params}:2:1: blocks.f.params_file: expected type INT >= 1 <= 10, found a number",
    ]


def test_params_file_with_a_yaml_error_does_not_quote_it(tmp_path: Path) -> None:
    params = write(tmp_path, f"a: [1, 2\nkey: {SECRET}\n", "params.yaml")
    issues = issues_of(write(tmp_path, TON.replace("PARAMS", str(params))))
    assert len(issues) == 1 and issues[0].startswith(f"{params}:2:")
    assert SECRET not in issues[0]


def test_extends_of_a_file_that_is_not_a_project(tmp_path: Path) -> None:
    other = write(tmp_path, f"root:x:0:0:{SECRET}\n", "passwd")
    p = write(tmp_path, f"extends: {other}\n" + HEAD)
    assert issues_of(p) == [f"{p}:1:1: extends: expected a project (a mapping of sections) "
                            f"in '{other}', found a string"]


# -- what only building finds ---------------------------------------------------------

def test_simulation_naming_an_unknown_device_fails_validate(
        capsys: pytest.CaptureFixture[str]) -> None:
    config = str(ROOT / "io_config" / "capsule_tracking.yaml")
    assert main(["validate", config, "--set", "simulation.adc_device=nope"]) == 2
    err = capsys.readouterr().err
    assert "simulation.adc_device: expected one of the devices ['adc', 'drives'], found 'nope'" \
        in err


def test_validated_project_builds(tmp_path: Path) -> None:
    """What validates also builds: the PLC that run would start (no device opened)."""
    project = load_project(canopen_project(tmp_path, EDS))
    plc = build_plc(project, VirtualClock())
    assert [d.name for d in plc.drivers] == ["can0"]


@pytest.mark.parametrize("case", ["eds", "nan", "initial"])
def test_validate_end_to_end(tmp_path: Path, case: str) -> None:
    if case == "eds":
        p = canopen_project(tmp_path, write(tmp_path, f"secret = {SECRET}\n", "random.eds"))
        needle = "devices.can0.drives.w1.eds: node 1: EDS file"
    elif case == "nan":
        p = write(tmp_path, LOWPASS.replace("CUTOFF", ".nan"))
        needle = "blocks.f.params.cutoff_hz: expected a finite number, found nan"
    else:
        p = write(tmp_path, HEAD + "variables:\n  v: {type: LREAL, initial: .nan, min: 0, "
                                   "max: 1}\n")
        needle = "variables.v.initial: expected a finite number, found nan"
    out = subprocess.run([sys.executable, "-m", "tools.cli", "validate", str(p)], cwd=ROOT,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith(str(p)) and needle in out.stderr
    assert SECRET not in out.stderr


def test_trace_into_a_missing_folder_fails_validate(tmp_path: Path) -> None:
    text = HEAD + "variables:\n  a: {type: BOOL}\ntrace:\n  path: TARGET\n"
    bad = write(tmp_path, text.replace("TARGET", str(tmp_path / "nope" / "t.csv")))
    assert issues_of(bad) == [f"{bad}:6:3: trace.path: expected a file in an existing, "
                              f"writable folder, found '{tmp_path / 'nope' / 't.csv'}'"]
    good = write(tmp_path, text.replace("TARGET", str(tmp_path / "t.csv")), "good.yaml")
    assert load_project(good).section("trace")["path"] == str(tmp_path / "t.csv")


def test_unknown_can_interface_fails_validate(tmp_path: Path) -> None:
    p = canopen_project(tmp_path, EDS)
    issues = issues_of(p, ["devices.can0.interface=sockcan"])
    assert len(issues) == 1
    assert issues[0].startswith("--set:1:1: devices.can0.interface: expected a python-can "
                                "interface (")
    assert issues[0].endswith("found 'sockcan'") and "socketcan" in issues[0]


# -- the HMI section's variable names ---------------------------------------------------

def test_an_hmi_view_naming_an_unknown_variable_is_a_validate_and_run_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    project = write(tmp_path, HEAD + textwrap.dedent("""\
        variables:
          level: {type: REAL}
          pump_on: {type: BOOL}
        hmi:
          trends: [level, levle, "pump_on"]
          parameters: [pump_on]
        """))
    assert main(["validate", str(project)]) == 2
    err = capsys.readouterr().err
    assert f"{project}:7:19: hmi.trends[1]: no variable or block parameter 'levle' " \
           f"(did you mean level?)" in err
    assert "trends[0]" not in err and "trends[2]" not in err and "parameters" not in err
    code = main(["run", str(project), "--virtual-time", "--duration", "0.1", "--hmi",
                 "127.0.0.1:0", "--quiet"])
    assert code == 2
    assert "hmi.trends[1]: no variable or block parameter 'levle'" in capsys.readouterr().err
