"""R_TRIG, F_TRIG, SR and RS; the STANDARD_BLOCKS name table."""

from __future__ import annotations

from function_blocks.standard import F_TRIG, R_TRIG, RS, SR, STANDARD_BLOCKS
from runtime.function_block import CycleContext, FunctionBlock


def run(block: FunctionBlock, port: str, pattern: str, out: str = "Q") -> str:
    result = []
    for k, c in enumerate(pattern):
        setattr(block, port, c == "1")
        block.call(CycleContext(now_s=k * 0.01, cycle=k))
        result.append("1" if getattr(block, out) else "0")
    return "".join(result)


def test_r_trig_one_cycle_pulse() -> None:
    assert run(R_TRIG(), "CLK", "0011100110") == "0010000100"


def test_r_trig_fires_on_first_call_when_clk_true() -> None:
    assert run(R_TRIG(), "CLK", "1110") == "1000"


def test_f_trig_one_cycle_pulse_and_no_fire_at_start() -> None:
    assert run(F_TRIG(), "CLK", "0011100110") == "0000010001"
    assert run(F_TRIG(), "CLK", "0000") == "0000"
    assert run(F_TRIG(), "CLK", "1100") == "0010"


def drive_latch(block: FunctionBlock, set_port: str, reset_port: str,
                seq: list[tuple[int, int]]) -> str:
    out = []
    for k, (s, r) in enumerate(seq):
        setattr(block, set_port, bool(s))
        setattr(block, reset_port, bool(r))
        block.call(CycleContext(now_s=k * 0.01, cycle=k))
        out.append("1" if block.Q1 else "0")  # type: ignore[attr-defined]
    return "".join(out)


SEQ = [(0, 0), (1, 0), (0, 0), (1, 1), (0, 0), (0, 1), (0, 0), (1, 1), (0, 1)]


def test_sr_set_dominant() -> None:
    assert drive_latch(SR(), "S1", "R", SEQ) == "011110010"


def test_rs_reset_dominant() -> None:
    assert drive_latch(RS(), "S", "R1", SEQ) == "011000000"


def test_table_has_every_standard_name_and_builds_blocks() -> None:
    for name in ("TON", "TOF", "TP", "R_TRIG", "F_TRIG", "CTU", "CTD", "CTUD", "SR", "RS"):
        cls = STANDARD_BLOCKS[name]
        assert cls.__name__ == name
        block = cls(name=f"my_{name.lower()}")
        block.call(CycleContext())
    assert set(SR.ports()) == {"S1", "R", "Q1"}
    assert set(RS.ports()) == {"S", "R1", "Q1"}
