"""Trace recorder: every cycle's values to CSV, like a TwinCAT Scope export.

The cycle thread calls :meth:`TraceRecorder.record` (or :meth:`TraceRecorder.sample`)
once per cycle. That call only copies the numbers into a preallocated block of rows
(a numpy array of ``chunk_rows`` rows); it does no file I/O and no text formatting. A
writer thread formats the rows and appends them to the CSV file.

No row is ever dropped: when the writer falls behind, full blocks queue up and new
ones are taken from a small free pool or allocated, so the queue is bounded only by
memory (a warning is logged when it passes ``warn_pending_rows``, then at each
doubling). ``stats()["dropped"]`` is 0 unless the file itself failed; a failure is
passed at once to ``on_failure`` (the PLC's fault report: a WARNING an operator sees)
and raised by :meth:`close`.

The file is flushed and closed by :meth:`close` (alias :meth:`stop`), when a ``with``
block ends (also by an exception or Ctrl-C, which raises ``KeyboardInterrupt`` in the
main thread), and at interpreter exit for a recorder that was never closed.
``close()`` is idempotent.

File layout::

    t_s,cycle,speed_mm_s,bz_mT[0],bz_mT[1],...,enabled
    # s,,mm/s,mT,mT,...,            <- only when units are given
    0.0,0,12.5,0.031,...,1

Array values expand into columns ``name[0]`` .. ``name[n-1]``. Integer and boolean
values are written as integers (``1``/``0`` for booleans), reals with the shortest
text that reads back to the same double (or ``float_format``). Values are held as
float64 between the two threads, so integers above 2**53 lose precision.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt

from runtime.errors import PlcError
from runtime.iec_types import IecType
from runtime.process_image import Variable
from runtime.trace_csv import ColumnKind, CsvRows, TraceColumn, column_layout

logger = logging.getLogger(__name__)

#: Rows formatted between two yields of the writer thread (about 0.2 ms of work).
_FORMAT_BATCH_ROWS = 32

TraceValue = bool | int | float | np.generic | npt.NDArray[Any] | Sequence[float]
SampleFn = Callable[[], Sequence[TraceValue]]


class TraceError(PlcError):
    """A trace file could not be written, or a row does not fit the declared columns."""


class _Chunk:
    """A preallocated block of rows and how many of them are committed."""

    __slots__ = ("data", "filled")

    def __init__(self, rows: int, width: int) -> None:
        self.data: npt.NDArray[np.float64] = np.empty((rows, width), dtype=np.float64)
        self.filled = 0


def _check_options(names: list[str], widths: dict[str, int], chunk_rows: int,
                   flush_interval_s: float, float_format: str | None) -> None:
    """The checks of :class:`TraceRecorder`'s arguments; raises :class:`TraceError`."""
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise TraceError(f"trace columns must be unique, found duplicates {dup}")
    for n in names:
        if not isinstance(n, str) or not n or any(c in n for c in ',\n"'):
            raise TraceError(f"expected a column name without ',', '\"' or newline, "
                             f"found {n!r}")
    for key, w in widths.items():
        if key not in names:
            raise TraceError(f"width given for {key!r}, which is not a trace column")
        if not isinstance(w, int) or w < 0:
            raise TraceError(f"expected a width >= 0 for {key!r}, found {w!r}")
    if chunk_rows < 1:
        raise TraceError(f"expected chunk_rows >= 1, found {chunk_rows}")
    if not flush_interval_s > 0.0:
        raise TraceError(f"expected flush_interval_s > 0, found {flush_interval_s}")
    if float_format is not None:
        try:
            format(1.5, float_format)
        except ValueError as err:
            raise TraceError(f"invalid float_format {float_format!r}: {err}") from err


class TraceRecorder:
    """Records one row per cycle to a CSV file through a writer thread.

    Parameters
    ----------
    path
        CSV file to create (overwritten).
    columns
        Names of the traced variables, in column order.
    sample_fn
        Optional callable returning this cycle's values (one per column, scalars or 1-D
        arrays), used by :meth:`sample`.
    widths
        Array length per column name (0 or absent: scalar). Columns not listed are
        sized from the first recorded row.
    units
        Unit text per column name; when any is non-empty, a second line
        ``# unit,unit,...`` (a CSV comment) follows the header.
    kinds
        Formatting per column name; columns not listed take theirs from the first row
        (bool and integer values -> :attr:`ColumnKind.INTEGER`, else REAL).
    chunk_rows
        Rows per preallocated block.
    flush_interval_s
        How often the writer thread wakes to write and flush (s).
    float_format
        Format spec for reals (e.g. ``".6g"``); None writes the shortest exact text.
    warn_pending_rows
        Log a warning when this many rows wait for the writer (then at each doubling).
    time_column, cycle_column
        Names of the two leading columns.
    on_failure
        Called once, from the writer thread, with the message when writing the file
        fails (the rows after it are dropped), so that the failure is known while
        the recording runs, not only at :meth:`close`.

    Raises
    ------
    TraceError
        When the file cannot be created or the columns are invalid.
    """

    def __init__(
        self,
        path: str | PathLike[str],
        columns: Sequence[str],
        sample_fn: SampleFn | None = None,
        *,
        widths: Mapping[str, int] | None = None,
        units: Mapping[str, str] | None = None,
        kinds: Mapping[str, ColumnKind] | None = None,
        chunk_rows: int = 1024,
        flush_interval_s: float = 0.2,
        float_format: str | None = None,
        warn_pending_rows: int = 1_000_000,
        time_column: str = "t_s",
        cycle_column: str = "cycle",
        on_failure: Callable[[str], None] | None = None,
    ) -> None:
        names = list(columns)
        widths = dict(widths or {})
        _check_options(names, widths, chunk_rows, flush_interval_s, float_format)
        self.path = path
        self.names = names
        self.sample_fn = sample_fn
        self._widths = widths
        self._units = dict(units or {})
        self._kinds = dict(kinds or {})
        self._chunk_rows = int(chunk_rows)
        self._flush_interval_s = float(flush_interval_s)
        self._float_format = float_format
        self._warn_rows = max(1, int(warn_pending_rows))
        self._time_column = time_column
        self._cycle_column = cycle_column
        self._on_failure = on_failure

        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._layout: list[TraceColumn] | None = None
        self._slots: list[tuple[int, int, int]] = []  # (start, stop, width) per column
        self._row_width = 0
        self._chunks: deque[_Chunk] = deque()
        self._free: deque[_Chunk] = deque()
        self._closed = False
        self._stopping = False
        self._failed = False
        self._error: BaseException | None = None
        self._error_reported = False
        self.rows_recorded = 0
        self.rows_written = 0
        self.dropped = 0
        self.rejected_after_close = 0
        self.peak_pending_rows = 0
        self._read_pos = 0
        self._csv: CsvRows | None = None  # the writer thread's, once the layout is known

        self._open(path)

    def _open(self, path: str | PathLike[str]) -> None:
        """Create the file and start the writer thread."""
        try:
            self._file = open(path, "w", encoding="utf-8", newline="")  # noqa: SIM115
        except OSError as err:
            raise TraceError(f"cannot create trace file {str(path)!r}: {err}") from err
        if len(self.names) == 0 or all(n in self._widths for n in self.names):
            self._set_layout(None)
        self._thread = threading.Thread(target=self._run, name=f"trace-writer:{path}",
                                        daemon=True)
        self._thread.start()
        atexit.register(self._close_at_exit)

    # ---------------------------------------------------------------- cycle thread

    def record(self, t_s: float, cycle: int, values: Sequence[TraceValue]) -> None:
        """Queue one row (cycle thread). Copies the numbers; no I/O, no formatting.

        Parameters
        ----------
        t_s
            Task clock time of the cycle (s).
        cycle
            Cycle number.
        values
            One value per column: a scalar, or a 1-D array of the column's width.

        Raises
        ------
        TraceError
            When ``values`` does not match the columns (count or array shape). A row
            given after :meth:`close` is not an error; it is counted in
            ``rejected_after_close``.
        """
        with self._lock:
            if self._closed:
                self.rejected_after_close += 1
                return
            if self._failed:
                self.rows_recorded += 1
                self.dropped += 1
                return
            n = len(values)
            if n != len(self._slots) and self._layout is not None:
                raise TraceError(f"expected {len(self._slots)} trace values "
                                 f"({', '.join(self.names)}), found {n}")
            if self._layout is None:
                self._set_layout(values)
            chunk = self._chunks[-1]
            i = chunk.filled
            if i == self._chunk_rows:
                chunk = self._new_tail()
                i = 0
            row = chunk.data[i]
            row[0] = t_s
            row[1] = cycle
            for k, (start, stop, width) in enumerate(self._slots):
                v = values[k]
                try:
                    if width == 0:
                        row[start] = v
                    else:
                        shape = v.shape if isinstance(v, np.ndarray) else np.shape(v)
                        if shape != (width,):
                            raise TraceError(f"trace column {self.names[k]!r}: expected "
                                             f"shape ({width},), found {shape}")
                        row[start:stop] = v
                except (TypeError, ValueError) as err:
                    raise TraceError(f"trace column {self.names[k]!r}: expected a number"
                                     f"{'' if width == 0 else ' array'}, found "
                                     f"{type(v).__name__} {v!r:.60}") from err
            chunk.filled = i + 1
            self.rows_recorded += 1

    def sample(self, t_s: float, cycle: int) -> None:
        """Record the row returned by ``sample_fn`` (cycle thread).

        Raises
        ------
        TraceError
            When no ``sample_fn`` was given, or as :meth:`record`.
        """
        if self.sample_fn is None:
            raise TraceError("sample() needs a sample_fn; give one or call record()")
        self.record(t_s, cycle, self.sample_fn())

    def _new_tail(self) -> _Chunk:
        # Called under the lock when the tail block is full.
        chunk = self._free.popleft() if self._free else _Chunk(self._chunk_rows,
                                                               self._row_width)
        chunk.filled = 0
        self._chunks.append(chunk)
        self._wake.set()
        return chunk

    def _set_layout(self, values: Sequence[TraceValue] | None) -> None:
        # Called once, under the lock or from the constructor.
        try:
            layout = column_layout(self.names, values, self._widths, self._kinds,
                                   self._units)
        except ValueError as err:
            raise TraceError(str(err)) from None
        slots: list[tuple[int, int, int]] = []
        pos = 2
        for col in layout:
            n = max(col.width, 1)
            slots.append((pos, pos + n, col.width))
            pos += n
        self._slots = slots
        self._row_width = pos
        self._chunks.append(_Chunk(self._chunk_rows, pos))
        for _ in range(2):
            self._free.append(_Chunk(self._chunk_rows, pos))
        self._layout = layout

    # ---------------------------------------------------------------- writer thread

    def _run(self) -> None:
        while True:
            self._wake.wait(self._flush_interval_s)
            self._wake.clear()
            stopping = self._stopping
            if not self._failed:
                try:
                    self._drain()
                except Exception as err:  # disk full, file gone: keep the error for close()
                    with self._lock:
                        self._failed = True
                        self._error = err
                    logger.error("trace %s: writing failed: %s", self.path, err)
                    if self._on_failure is not None:
                        self._on_failure(f"trace {str(self.path)!r}: writing failed after "
                                         f"{self.rows_written} rows: {err}; the rows "
                                         "after them are dropped")
            if stopping:
                return

    def _drain(self) -> None:
        with self._lock:
            layout = self._layout
        if layout is None:
            return
        if self._csv is None:
            self._csv = CsvRows(layout, self._float_format)
            self._file.write(self._csv.header(self._time_column, self._cycle_column,
                                              with_units=any(self._units.values())))
        wrote = False
        while True:
            with self._lock:
                if not self._chunks:
                    break
                head = self._chunks[0]
                filled = head.filled
                is_tail = head is self._chunks[-1]
                pending = (len(self._chunks) - 1) * self._chunk_rows + self._chunks[-1].filled
            pending -= self._read_pos
            if pending > self.peak_pending_rows:
                self.peak_pending_rows = pending
            if pending >= self._warn_rows:
                logger.warning("trace %s: %d rows wait for the writer (memory grows)",
                               self.path, pending)
                self._warn_rows *= 2
            while self._read_pos < filled:
                stop = min(filled, self._read_pos + _FORMAT_BATCH_ROWS)
                self._file.write(self._csv.lines(head.data[self._read_pos:stop]))
                self.rows_written += stop - self._read_pos
                self._read_pos = stop
                wrote = True
                # Hand the GIL back between batches: a cycle thread waking up would
                # otherwise wait for the interpreter's switch interval (5 ms).
                time.sleep(0)
            if filled == self._chunk_rows and not is_tail:
                with self._lock:
                    self._chunks.popleft()
                    if len(self._free) < 4:
                        head.filled = 0
                        self._free.append(head)
                self._read_pos = 0
                continue
            break
        if wrote:
            self._file.flush()

    # ---------------------------------------------------------------- lifecycle

    def close(self) -> None:
        """Write every queued row, flush and close the file, stop the writer thread.

        Idempotent. Rows recorded after this call are counted in
        ``rejected_after_close``.

        Raises
        ------
        TraceError
            Once, when the file could not be written (the rows not written are
            counted in ``dropped``).
        """
        with self._lock:
            already = self._closed
            self._closed = True
        if not already:
            atexit.unregister(self._close_at_exit)
            if self._layout is None:
                with self._lock:
                    self._set_layout(None)
            self._stopping = True
            self._wake.set()
            if self._thread is not threading.current_thread():
                self._thread.join()
            try:
                self._file.close()
            except OSError as err:
                if self._error is None:
                    self._error = err
                    self._failed = True
            if self._failed:
                self.dropped = self.rows_recorded - self.rows_written
        if self._error is not None and not self._error_reported:
            self._error_reported = True
            raise TraceError(f"trace {str(self.path)!r}: writing failed after "
                             f"{self.rows_written} rows: {self._error}") from self._error

    def _close_at_exit(self) -> None:
        # Interpreter exit with the recorder still open: flush, report, never raise.
        try:
            self.close()
        except TraceError as err:
            logger.error("%s", err)

    def stop(self) -> None:
        """Same as :meth:`close`."""
        self.close()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has been called."""
        return self._closed

    @property
    def layout(self) -> list[TraceColumn] | None:
        """The columns with their widths, once known (None before the first row)."""
        return None if self._layout is None else list(self._layout)

    def stats(self) -> dict[str, int | bool]:
        """Counters: rows recorded, written, pending, dropped, the peak of pending rows."""
        return {
            "rows_recorded": self.rows_recorded,
            "rows_written": self.rows_written,
            "rows_pending": max(0, self.rows_recorded - self.rows_written - self.dropped),
            "dropped": self.dropped,
            "rejected_after_close": self.rejected_after_close,
            "peak_pending_rows": self.peak_pending_rows,
            "failed": self._failed,
        }

    def __enter__(self) -> TraceRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
            return
        # Do not mask the exception that ends the block with a file error.
        try:
            self.close()
        except TraceError as err:
            logger.error("%s", err)


def recorder_for_variables(path: str | PathLike[str], variables: Sequence[Variable],
                           **options: Any) -> TraceRecorder:
    """A recorder of process-image variables, with widths, units and a sample_fn.

    Parameters
    ----------
    path
        CSV file to create.
    variables
        Variables to trace, in column order; STRING variables are left out
        (with a logged warning).
    **options
        Further keyword options of :class:`TraceRecorder`.
    """
    vs = []
    for v in variables:
        if v.iec_type is IecType.STRING:
            # Text has no place in the numeric row buffer; leave it out, say so.
            logger.warning("trace: STRING variable %r is not traced", v.name)
        else:
            vs.append(v)
    widths = {v.name: (v.shape[0] if v.shape else 0) for v in vs}
    for v in vs:
        if len(v.shape) > 1:
            raise TraceError(f"variable {v.name!r}: expected a scalar or a 1-D array, "
                             f"found shape {v.shape}")
    units = {v.name: v.unit for v in vs}
    kinds = {v.name: (ColumnKind.INTEGER if v.iec_type.is_integer
                      or v.iec_type.dtype == np.bool_ else ColumnKind.REAL) for v in vs}

    def sample() -> list[TraceValue]:
        return [v.value for v in vs]

    opts: dict[str, Any] = {"widths": widths, "units": units, "kinds": kinds}
    opts.update(options)
    return TraceRecorder(path, [v.name for v in vs], sample, **opts)
