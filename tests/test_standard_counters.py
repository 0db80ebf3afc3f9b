"""CTU, CTD, CTUD: edges, priorities, saturation at the type limits."""

from __future__ import annotations

from typing import Any, TypeVar

import pytest

from function_blocks.standard import (
    CTD,
    CTD_UDINT,
    CTU,
    CTU_DINT,
    CTU_ULINT,
    CTUD,
    STANDARD_BLOCKS,
)
from runtime.function_block import CycleContext, FunctionBlock

B = TypeVar("B", bound=FunctionBlock)


def step(block: B, k: int = 0, **inputs: Any) -> B:
    for key, value in inputs.items():
        setattr(block, key, value)
    block.call(CycleContext(now_s=k * 0.01, cycle=k))
    return block


def test_ctu_counts_rising_edges_only() -> None:
    ctu = CTU()
    cus = [0, 1, 1, 1, 0, 1, 0, 1, 1]
    cvs = []
    qs = []
    for k, cu in enumerate(cus):
        step(ctu, k, CU=bool(cu), R=False, PV=3)
        cvs.append(ctu.CV)
        qs.append(ctu.Q)
    assert cvs == [0, 1, 1, 1, 1, 2, 2, 3, 3]
    assert qs == [False] * 7 + [True, True]


def test_ctu_reset_has_priority_and_consumes_the_edge() -> None:
    ctu = CTU()
    step(ctu, 0, CU=True, PV=2)
    assert ctu.CV == 1
    step(ctu, 1, CU=False)
    step(ctu, 2, CU=True, R=True)  # edge while R: not counted
    assert ctu.CV == 0
    step(ctu, 3, CU=True, R=False)  # still TRUE: no new edge
    assert ctu.CV == 0
    assert not ctu.Q


def test_ctu_pv_zero_q_true() -> None:
    ctu = step(CTU(), 0, CU=False, PV=0)
    assert ctu.Q


def test_ctu_saturates_at_int_limit() -> None:
    ctu = CTU()
    ctu.CV = 32766
    for k in range(6):
        step(ctu, k, CU=k % 2 == 0, PV=100)
    assert ctu.CV == 32767


def test_ctu_dint_and_ulint_limits() -> None:
    ctu = CTU_DINT()
    ctu.CV = 2**31 - 1
    step(ctu, 0, CU=True, PV=5)
    assert ctu.CV == 2**31 - 1
    big = CTU_ULINT()
    big.CV = 2**64 - 2
    step(big, 0, CU=True, PV=5)
    step(big, 1, CU=False)
    step(big, 2, CU=True)
    assert big.CV == 2**64 - 1


def test_ctd_load_then_count_down_to_negative_and_saturate() -> None:
    ctd = CTD()
    step(ctd, 0, LD=True, PV=2, CD=True)
    assert ctd.CV == 2 and not ctd.Q  # LD has priority over the edge
    cvs = []
    for k, cd in enumerate([0, 1, 0, 1, 0, 1]):
        step(ctd, k + 1, LD=False, CD=bool(cd))
        cvs.append(ctd.CV)
    assert cvs == [2, 1, 1, 0, 0, -1]
    assert ctd.Q
    ctd.CV = -32768
    step(ctd, 10, CD=False)
    step(ctd, 11, CD=True)
    assert ctd.CV == -32768


def test_ctd_unsigned_stops_at_zero() -> None:
    ctd = CTD_UDINT()
    step(ctd, 0, LD=True, PV=1)
    for k in range(1, 6):
        step(ctd, k, LD=False, CD=k % 2 == 1)
    assert ctd.CV == 0
    assert ctd.Q


def test_ctud_up_down_and_simultaneous_edges_cancel() -> None:
    c = CTUD()
    seq = [  # (CU, CD) -> expected CV
        ((1, 0), 1), ((0, 0), 1), ((1, 0), 2), ((0, 1), 1), ((0, 0), 1),
        ((1, 1), 1),  # both rise: cancel
        ((1, 1), 1),  # both held: no edge
        ((0, 1), 1),  # CD held since last cycle: no edge
        ((1, 1), 2),  # only CU rises
        ((0, 0), 2), ((0, 1), 1), ((0, 0), 1), ((0, 1), 0), ((0, 0), 0), ((0, 1), -1),
    ]
    for k, ((cu, cd), cv) in enumerate(seq):
        step(c, k, CU=bool(cu), CD=bool(cd), PV=2)
        assert cv == c.CV, k
    assert c.QD and not c.QU


def test_ctud_reset_wins_over_load_and_load_over_count() -> None:
    c = CTUD()
    step(c, 0, R=True, LD=True, PV=5, CU=True)
    assert c.CV == 0 and c.QD and not c.QU
    step(c, 1, R=False, LD=True, CU=False)
    assert c.CV == 5 and c.QU and not c.QD
    step(c, 2, LD=True, CU=True)
    assert c.CV == 5
    step(c, 3, LD=False, CU=False)
    step(c, 4, CU=True)
    assert c.CV == 6


def test_ctud_saturates_both_ways() -> None:
    c = CTUD()
    c.CV = 32767
    step(c, 0, CU=True, PV=1)
    assert c.CV == 32767
    c.CV = -32768
    step(c, 1, CU=False, CD=True)
    assert c.CV == -32768


@pytest.mark.parametrize(
    ("name", "inputs", "outputs"),
    [
        ("CTU", {"CU", "R", "PV"}, {"Q", "CV"}),
        ("CTD", {"CD", "LD", "PV"}, {"Q", "CV"}),
        ("CTUD", {"CU", "CD", "R", "LD", "PV"}, {"QU", "QD", "CV"}),
    ],
)
def test_counter_ports_have_iec_names(name: str, inputs: set[str], outputs: set[str]) -> None:
    cls = STANDARD_BLOCKS[name]
    assert set(cls.ports_of("input")) == inputs
    assert set(cls.ports_of("output")) == outputs
    assert cls.ports()["CV"].iec_type.value == "INT"
    assert STANDARD_BLOCKS[name + "_DINT"].ports()["CV"].iec_type.value == "DINT"


def test_reset_returns_counter_to_zero() -> None:
    c = CTU()
    step(c, 0, CU=True, PV=1)
    assert c.Q
    c.reset()
    assert c.CV == 0 and not c.Q
    step(c, 1, CU=True)  # edge memory cleared too: counts again
    assert c.CV == 1
