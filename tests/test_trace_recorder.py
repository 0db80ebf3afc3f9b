"""TraceRecorder: every row written, arrays expanded, flush on exit paths, no leaks."""

from __future__ import annotations

import csv
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from waiting import wait_for

from io_config.builder import attach_trace, build_plc, make_clock
from runtime.address import Area
from runtime.faults import Severity
from runtime.iec_types import IecType
from runtime.plc import PlcState
from runtime.process_image import Variable
from runtime.trace import ColumnKind, TraceError, TraceRecorder
from tools.run.project_loading import load

DEMO = Path(__file__).resolve().parents[1] / "io_config" / "demo_standard_blocks.yaml"


@pytest.fixture(autouse=True)
def no_trace_writer_left() -> Iterator[None]:
    before = set(threading.enumerate())
    yield
    leaked = [t for t in threading.enumerate() if t not in before and t.is_alive()]
    assert leaked == [], f"leaked threads: {leaked}"


def read_rows(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


def test_every_row_written_across_many_chunks(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    rec = TraceRecorder(path, ["x", "flag"], chunk_rows=16)
    n = 2000
    for k in range(n):
        rec.record(k * 0.01, k, [k * 0.5, k % 3 == 0])
    rec.close()
    rows = read_rows(path)
    assert rows[0] == ["t_s", "cycle", "x", "flag"]
    body = rows[1:]
    assert len(body) == n
    for k, row in enumerate(body):
        assert float(row[0]) == k * 0.01
        assert row[1] == str(k)
        assert float(row[2]) == k * 0.5
        assert row[3] == ("1" if k % 3 == 0 else "0")
    st = rec.stats()
    assert st["rows_recorded"] == n and st["rows_written"] == n
    assert st["dropped"] == 0 and st["rows_pending"] == 0


def test_arrays_expand_and_units_line(tmp_path: Path) -> None:
    path = tmp_path / "a.csv"
    bz = np.arange(25, dtype=float) / 7.0
    with TraceRecorder(path, ["speed_mm_s", "bz_mT"],
                       units={"speed_mm_s": "mm/s", "bz_mT": "mT"}) as rec:
        rec.record(0.0, 0, [1.5, bz])
        bz[0] = -3.25  # the recorder copied the row: this must not show in row 1
        rec.record(0.01, 1, [2.5, bz])
    rows = read_rows(path)
    assert rows[0] == ["t_s", "cycle", "speed_mm_s"] + [f"bz_mT[{i}]" for i in range(25)]
    assert rows[1][0] == "# s" and rows[1][2] == "mm/s" and rows[1][3:] == ["mT"] * 25
    assert [float(v) for v in rows[2][3:]] == (np.arange(25) / 7.0).tolist()  # exact
    assert float(rows[3][3]) == -3.25
    assert len(rows) == 4


def test_flush_on_exception_inside_with_block(tmp_path: Path) -> None:
    path = tmp_path / "e.csv"
    with pytest.raises(RuntimeError, match="boom"), \
            TraceRecorder(path, ["v"], flush_interval_s=600.0) as rec:
        for k in range(37):
            rec.record(k * 0.01, k, [float(k)])
        raise RuntimeError("boom")
    assert rec.closed
    assert len(read_rows(path)) == 1 + 37


def test_flush_on_keyboard_interrupt_inside_with_block(tmp_path: Path) -> None:
    path = tmp_path / "k.csv"
    with pytest.raises(KeyboardInterrupt), TraceRecorder(path, ["v"]) as rec:
        rec.record(0.0, 0, [1.0])
        raise KeyboardInterrupt
    assert len(read_rows(path)) == 2


def test_close_twice_and_stop_are_safe(tmp_path: Path) -> None:
    rec = TraceRecorder(tmp_path / "c.csv", ["v"])
    rec.record(0.0, 0, [1.0])
    rec.close()
    rec.close()
    rec.stop()
    rec.record(0.01, 1, [2.0])  # after close: counted, not written, no error
    assert rec.stats()["rejected_after_close"] == 1
    assert len(read_rows(tmp_path / "c.csv")) == 2


def test_header_written_even_without_rows(tmp_path: Path) -> None:
    path = tmp_path / "h.csv"
    TraceRecorder(path, ["a", "b"], widths={"b": 2}).close()
    assert read_rows(path) == [["t_s", "cycle", "a", "b[0]", "b[1]"]]


def test_wrong_rows_are_refused_with_what_arrived(tmp_path: Path) -> None:
    with TraceRecorder(tmp_path / "w.csv", ["bz_mT"], widths={"bz_mT": 25}) as rec:
        with pytest.raises(TraceError, match=r"expected shape \(25,\), found \(24,\)"):
            rec.record(0.0, 0, [np.zeros(24)])
        with pytest.raises(TraceError, match="expected 1 trace values"):
            rec.record(0.0, 0, [np.zeros(25), 1.0])
        with pytest.raises(TraceError, match="expected a number"):
            rec.record(0.0, 0, [["a"] * 25])  # type: ignore[list-item]
        rec.record(0.0, 0, [np.ones(25)])
    rows = read_rows(tmp_path / "w.csv")
    assert len(rows) == 2  # only the good row


def test_bad_construction_is_refused(tmp_path: Path) -> None:
    with pytest.raises(TraceError, match="unique"):
        TraceRecorder(tmp_path / "d.csv", ["a", "a"])
    with pytest.raises(TraceError, match="cannot create"):
        TraceRecorder(tmp_path / "missing_dir" / "x.csv", ["a"])
    with pytest.raises(TraceError, match="not a trace column"):
        TraceRecorder(tmp_path / "d.csv", ["a"], widths={"b": 3})


class _BlockingFile:
    """Wraps the real file; write() waits until released (a writer that falls behind)."""

    def __init__(self, inner: Any, release: threading.Event) -> None:
        self.inner = inner
        self.release = release

    def write(self, text: str) -> int:
        self.release.wait()
        return int(self.inner.write(text))

    def flush(self) -> None:
        self.inner.flush()

    def close(self) -> None:
        self.inner.close()


def test_no_row_lost_when_writer_falls_behind(tmp_path: Path) -> None:
    path = tmp_path / "slow.csv"
    release = threading.Event()
    rec = TraceRecorder(path, ["v"], chunk_rows=8, widths={"v": 0})
    rec._file = _BlockingFile(rec._file, release)  # type: ignore[assignment]
    try:
        for k in range(500):  # ~60 chunks queue up while the writer is stuck
            rec.record(k * 0.01, k, [float(k)])
        assert rec.stats()["rows_recorded"] == 500
    finally:
        release.set()
        rec.close()
    rows = read_rows(path)
    assert [int(r[1]) for r in rows[1:]] == list(range(500))
    assert rec.stats()["dropped"] == 0


class _FailingFile:
    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def write(self, text: str) -> int:
        raise OSError(28, "No space left on device")

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self.inner.close()


def test_write_failure_reported_once_by_close(tmp_path: Path) -> None:
    rec = TraceRecorder(tmp_path / "f.csv", ["v"], widths={"v": 0})
    rec._file = _FailingFile(rec._file)  # type: ignore[assignment]
    rec.record(0.0, 0, [1.0])
    with pytest.raises(TraceError, match="No space left"):
        rec.close()
    rec.close()  # second close: quiet
    assert rec.stats()["dropped"] == 1


def test_sample_fn_and_for_variables(tmp_path: Path) -> None:
    speed = Variable("axis.speed_mm_s", Area.MEMORY, IecType.LREAL, unit="mm/s")
    bz = Variable("sensors.bz_mT", Area.INPUT, IecType.LREAL, shape=(3,), unit="mT")
    count = Variable("count", Area.MEMORY, IecType.DINT)
    text = Variable("state_text", Area.MEMORY, IecType.STRING, value="RUN")
    path = tmp_path / "v.csv"
    with TraceRecorder.for_variables(path, [speed, text, bz, count]) as rec:
        for k in range(3):
            speed.set(0.1 * k)
            bz.set([k, k + 1.0, k + 2.0])
            count.set(k)
            rec.sample(k * 0.01, k)
    rows = read_rows(path)
    assert rows[0] == ["t_s", "cycle", "axis.speed_mm_s", "sensors.bz_mT[0]",
                       "sensors.bz_mT[1]", "sensors.bz_mT[2]", "count"]
    assert rows[1] == ["# s", "", "mm/s", "mT", "mT", "mT", ""]
    assert rows[4] == ["0.02", "2", "0.2", "2.0", "3.0", "4.0", "2"]
    layout = rec.layout
    assert layout is not None and layout[2].kind is ColumnKind.INTEGER


def test_sample_without_sample_fn_is_an_error(tmp_path: Path) -> None:
    with TraceRecorder(tmp_path / "s.csv", ["v"]) as rec, \
            pytest.raises(TraceError, match="sample_fn"):
        rec.sample(0.0, 0)


def test_float_format_option(tmp_path: Path) -> None:
    path = tmp_path / "ff.csv"
    with TraceRecorder(path, ["v"], float_format=".3f") as rec:
        rec.record(0.0, 0, [1 / 3])
        rec.record(0.01, 1, [float("nan")])
    rows = read_rows(path)
    assert rows[1][2] == "0.333"
    assert rows[2][2] == "nan"


def test_unclosed_recorder_is_flushed_at_interpreter_exit(tmp_path: Path) -> None:
    path = tmp_path / "exit.csv"
    script = (
        "import sys\n"
        "from runtime.trace import TraceRecorder\n"
        "rec = TraceRecorder(sys.argv[1], ['v'], flush_interval_s=600.0)\n"
        "for k in range(100):\n"
        "    rec.record(k * 0.01, k, [float(k)])\n"
    )
    repo = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", script, str(path)], cwd=repo,
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    assert len(read_rows(path)) == 101


DEV_FULL = Path("/dev/full")
"""Linux's always-full device: every flush fails with ENOSPC."""


@pytest.mark.skipif(not DEV_FULL.exists(), reason="no /dev/full on this OS")
def test_write_failure_is_passed_on_while_recording() -> None:
    messages: list[str] = []
    rec = TraceRecorder(DEV_FULL, ["v"], widths={"v": 0}, flush_interval_s=0.01,
                        on_failure=messages.append)
    try:
        rec.record(0.0, 0, [1.0])
        wait_for("the writer's failure", lambda: bool(messages), 10.0)
        rec.record(0.01, 1, [2.0])
        assert len(messages) == 1 and "No space left on device" in messages[0]
        assert rec.stats()["failed"] is True
    finally:
        with pytest.raises(TraceError, match="No space left"):
            rec.close()
    assert len(messages) == 1  # once, not again at close


@pytest.mark.skipif(not DEV_FULL.exists(), reason="no /dev/full on this OS")
def test_a_trace_that_cannot_be_written_is_a_warning_fault_of_the_running_plc() -> None:
    project = load(str(DEMO))
    plc = build_plc(project, make_clock(project, virtual=True))
    attach_trace(plc, project, DEV_FULL)
    try:
        deadline = time.monotonic() + 20.0
        while not any(f.code == "trace_write_failed" for f in plc.faults):
            assert time.monotonic() < deadline, "no trace_write_failed fault"
            plc.run(1.0)
        fault = next(f for f in plc.faults if f.code == "trace_write_failed")
        assert fault.severity is Severity.WARNING and fault.source == "trace"
        assert "No space left on device" in fault.message
        plc.run(0.1)
        assert plc.state is PlcState.RUN  # the machine goes on; the operator knows
    finally:
        with pytest.raises(TraceError):
            plc.close()
