"""Timing diagrams of TON, TOF and TP walked cycle by cycle on an explicit clock."""

from __future__ import annotations

import pytest

from function_blocks.standard import STANDARD_BLOCKS, TOF, TON, TP
from runtime.function_block import CycleContext, FunctionBlock

DT_S = 0.01


def bits(text: str) -> list[bool]:
    """'0011' -> [False, False, True, True] (spaces ignored)."""
    return [c == "1" for c in text.replace(" ", "")]


def walk(block: FunctionBlock, in_bits: str, pt_s: float,
         times_s: list[float] | None = None) -> tuple[str, list[float]]:
    """Run one call per cycle; return Q as a bit string and ET per cycle."""
    q = []
    et = []
    ins = bits(in_bits)
    times = times_s if times_s is not None else [k * DT_S for k in range(len(ins))]
    for k, (x, t) in enumerate(zip(ins, times, strict=True)):
        block.IN = x  # type: ignore[attr-defined]
        block.PT = pt_s  # type: ignore[attr-defined]
        block.call(CycleContext(now_s=t, dt_s=DT_S, cycle=k))
        q.append("1" if block.Q else "0")  # type: ignore[attr-defined]
        et.append(block.ET)  # type: ignore[attr-defined]
    return "".join(q), et


def test_ton_diagram() -> None:
    q, et = walk(TON(), "0111111100", 0.05)
    assert q == "0000001100"
    assert et == pytest.approx([0, 0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.05, 0, 0])


def test_ton_pulse_shorter_than_pt_never_sets_q() -> None:
    q, et = walk(TON(), "0111100111100", 0.05)
    assert q == "0000000000000"
    assert max(et) == pytest.approx(0.03)
    assert et[5] == 0.0  # reset on falling IN


def test_ton_pt_zero_follows_in() -> None:
    q, et = walk(TON(), "0110100", 0.0)
    assert q == "0110100"
    assert et == [0.0] * 7


def test_ton_in_true_at_first_call_starts_timing() -> None:
    q, _ = walk(TON(), "1111", 0.02)
    assert q == "0011"


def test_ton_accumulated_float_clock_still_exact() -> None:
    # now_s built by repeated addition, as a drifting task clock would be.
    times = []
    t = 0.7
    for _ in range(12):
        times.append(t)
        t += 0.1
    q, _ = walk(TON(), "111111111111", 0.3, times)
    assert q == "000111111111"


def test_ton_measures_time_not_cycles() -> None:
    # Irregular cycle times: Q at the first cycle with elapsed >= PT.
    times = [0.0, 0.004, 0.019, 0.020, 0.033, 0.05]
    q, et = walk(TON(), "111111", 0.02, times)
    assert q == "000111"
    assert et[2] == pytest.approx(0.019)


def test_ton_reset_clears_outputs_and_state() -> None:
    ton = TON()
    walk(ton, "1111111", 0.02)
    assert ton.Q
    ton.reset()
    assert not ton.Q and ton.ET == 0.0
    ton.IN = True
    ton.PT = 0.02
    ton.call(CycleContext(now_s=100.0))
    assert not ton.Q  # timing restarted after reset


def test_tof_diagram() -> None:
    q, et = walk(TOF(), "011000001010000", 0.03)
    assert q == "011111001111110"
    assert et[3:7] == pytest.approx([0.0, 0.01, 0.02, 0.03])
    assert et[7] == pytest.approx(0.03)  # stays at PT until IN rises
    assert et[8] == 0.0


def test_tof_initially_false_gives_false() -> None:
    q, et = walk(TOF(), "0000", 0.03)
    assert q == "0000"
    assert et == [0.0] * 4


def test_tof_pt_zero_follows_in() -> None:
    q, _ = walk(TOF(), "0110100", 0.0)
    assert q == "0110100"


def test_tp_diagram_not_retriggerable() -> None:
    q, et = walk(TP(), "0101000111100", 0.03)
    assert q == "0111000111000"
    assert et == pytest.approx([0, 0, 0.01, 0.02, 0, 0, 0, 0, 0.01, 0.02, 0.03, 0, 0])


def test_tp_pulse_is_exactly_pt_whatever_in_does() -> None:
    for pattern in ("0100000000", "0111111111", "0110110000"):
        q, _ = walk(TP(), pattern, 0.05)
        assert q.count("1") == 5, pattern
        assert q.startswith("011111"), pattern


def test_tp_edge_in_cycle_where_pulse_ends_starts_next() -> None:
    q, _ = walk(TP(), "01001000", 0.03)
    assert q == "01111110"


def test_tp_pt_zero_gives_no_pulse() -> None:
    q, _ = walk(TP(), "0101100", 0.0)
    assert q == "0000000"


def test_tp_in_true_at_first_call_is_an_edge() -> None:
    q, _ = walk(TP(), "11111", 0.02)
    assert q == "11000"


def test_negative_preset_counts_as_zero() -> None:
    q, _ = walk(TON(), "0110", -1.0)
    assert q == "0110"


@pytest.mark.parametrize("name", ["TON", "TOF", "TP"])
def test_timer_ports_have_iec_names(name: str) -> None:
    cls = STANDARD_BLOCKS[name]
    assert set(cls.ports_of("input")) == {"IN", "PT"}
    assert set(cls.ports_of("output")) == {"Q", "ET"}
    assert cls.ports()["PT"].iec_type.value == "TIME"
