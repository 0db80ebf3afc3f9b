"""Settings declared once: the schema and the typed record from the same dataclass fields."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import pytest

from runtime.drivers.settings_resolver import resolve_settings
from runtime.errors import ConfigError
from runtime.schema import ListOf, MapOf, Record, Scalar
from runtime.settings_record import bind, record_schema, required_setting, setting


class Parity(Enum):
    NONE = "none"
    EVEN = "even"


class Mode(Enum):
    CSP = 8
    PP = 1


@dataclass(frozen=True)
class Port:
    device: Path = required_setting(Scalar("str", doc="serial device"))
    baud: int = setting(Scalar("int", default=19200, minimum=1200))
    timeout_s: float = setting(Scalar("float", default=0.5, minimum=0.0), key="timeout")
    parity: Parity = setting(Scalar("str", default="none", choices=("none", "even")))
    mode: Mode = setting(Scalar("str", default="csp", choices=("csp", "pp")))
    limit: int | None = setting(Scalar("int", minimum=0))
    names: tuple[str, ...] = setting(ListOf(Scalar("str")), default=())
    units: tuple[int, ...] = setting(MapOf(Scalar("int")), bound=False, default=())
    label: str = ""


SCHEMA = record_schema(Port, doc="a port", extra={"alias": Scalar("str")})


def test_the_schema_is_the_fields_in_order_with_keys_defaults_and_extra_keys() -> None:
    assert isinstance(SCHEMA, Record)
    assert list(SCHEMA.fields) == ["device", "baud", "timeout", "parity", "mode", "limit",
                                   "names", "units", "alias"]
    assert SCHEMA.required == ("device",)
    assert SCHEMA.doc == "a port"
    baud = SCHEMA.fields["baud"]
    assert isinstance(baud, Scalar) and baud.default == 19200 and baud.minimum == 1200


def test_bind_converts_each_value_to_its_annotated_type() -> None:
    resolved = resolve_settings(SCHEMA, {"device": "/dev/ttyS0", "timeout": 1,
                                         "parity": "even", "mode": "pp",
                                         "names": ["a", "b"], "units": {"x": 1}})
    port = bind(Port, resolved, units=(1,), label="x")
    assert port == Port(device=Path("/dev/ttyS0"), baud=19200, timeout_s=1.0,
                        parity=Parity.EVEN, mode=Mode.PP, limit=None, names=("a", "b"),
                        units=(1,), label="x")
    assert isinstance(port.timeout_s, float) and isinstance(port.device, Path)


def test_the_resolver_checks_what_the_fields_declare() -> None:
    with pytest.raises(ConfigError) as info:
        resolve_settings(SCHEMA, {"baud": 300, "parity": "odd"})
    text = "\n".join(info.value.issues)
    assert "device" in text and "baud" in text and "parity" in text


def test_a_required_field_that_is_neither_bound_nor_given_is_a_type_error() -> None:
    @dataclass(frozen=True)
    class Computed:
        nodes: tuple[int, ...] = required_setting(ListOf(Scalar("int")), bound=False)

    with pytest.raises(TypeError, match=r"Computed\.nodes: not bound and not given"):
        bind(Computed, {"nodes": [1]})
    assert bind(Computed, {"nodes": [1]}, nodes=(1,)).nodes == (1,)
