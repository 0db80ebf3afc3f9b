"""``plc opcua-user add`` and ``plc run --opcua`` / the ``opcua:`` section."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from hmi.opcua.users import UserBook
from tools.cli import main

ROOT = Path(__file__).resolve().parents[1]
CAPSULE = ROOT / "io_config" / "capsule_tracking.yaml"


def test_opcua_user_add_stores_a_hash(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    users = tmp_path / "users.yaml"
    monkeypatch.setattr("sys.stdin", io.StringIO("pa55word\n"))
    assert main(["opcua-user", "add", str(users), "bob", "--password-stdin"]) == 0
    assert "added bob" in capsys.readouterr().out
    assert "pa55word" not in users.read_text()
    assert UserBook.load(users).check("bob", "pa55word")
    monkeypatch.setattr("sys.stdin", io.StringIO("\n"))
    assert main(["opcua-user", "add", str(users), "bob", "--password-stdin"]) == 2
    assert "non-empty password" in capsys.readouterr().err


def test_run_with_opcua_announces_the_endpoint(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(CAPSULE), "--virtual-time", "--duration", "0.3", "--no-hmi",
                 "--quiet", "--opcua", "127.0.0.1:0"])
    err = capsys.readouterr().err
    assert code in (0, 1), err
    assert "plc: OPC UA at opc.tcp://127.0.0.1:" in err
    assert "urn:capsule-plc:capsule-tracking" in err


def test_run_opcua_bad_address_is_a_config_error(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(CAPSULE), "--virtual-time", "--duration", "0.1", "--no-hmi",
                 "--quiet", "--opcua", "127.0.0.1:70000"])
    assert code == 2
    assert "--opcua:1:1: opcua: expected HOST:PORT" in capsys.readouterr().err


def test_opcua_section_users_file_must_exist(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["validate", str(CAPSULE), "--set", "opcua.enabled=true",
                 "--set", f"opcua.users_file={tmp_path / 'absent.yaml'}"])
    assert code == 2
    assert "opcua.users_file" in capsys.readouterr().err


def test_opcua_section_unknown_key_is_a_config_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(CAPSULE), "--set", "opcua.prot=4840"]) == 2
    assert "opcua.prot" in capsys.readouterr().err
