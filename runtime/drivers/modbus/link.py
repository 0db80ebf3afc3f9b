"""The worker thread that owns one Modbus client: bounded exchanges, background reconnect.

The cycle never touches the socket. It hands the link one *job* (a function of the
client, e.g. "read 25 input registers") and either waits for the outcome with a bound
(sync read) or takes it at the next cycle (prefetch). At most one job is in flight: a
cycle that finds the previous job still running gets ``BUSY`` instead of queueing
behind it, so a slow or silent device can never make the cycle wait past its timeout.

When the connection is lost, the next job tries to reconnect at once, and after a
failed attempt at most once per ``reconnect_ms``; a job that arrives in between fails
at once with ``DISCONNECTED``. A connection attempt blocks the worker, never the cycle.

On the virtual clock, where the cycle waits for the answer anyway, an exchange can run
*inline* on the cycle thread instead (:meth:`ModbusLink.send_inline`): the request is
sent at once, the answer received later by :meth:`ModbusLink.finish_inline`, with the
same failure mapping, timeouts and reconnection as on the worker. The same frames go
over the same socket; what is saved is two thread hand-offs per exchange, which with
the simulated devices in-process cost more than the exchange itself.

The virtual clock promises the same run whatever the host's load, but a device's
``timeout_ms`` is real time, and a loaded host can delay a simulated device's thread
past a few milliseconds. There (:meth:`ModbusLink.use_virtual_clock`), a device that
answered its last request is given at least :data:`VIRTUAL_CLOCK_ANSWER_S` for the
next answer; once it has missed one, further requests wait only ``timeout_ms`` until
it answers again, so that a device that really went silent costs one long wait.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from pymodbus.client.base import ModbusBaseSyncClient
from pymodbus.exceptions import ConnectionException, ModbusException, ModbusIOException
from pymodbus.pdu import ModbusPDU

from runtime.errors import DriverError

Job = Callable[[ModbusBaseSyncClient], Any]
"""One exchange run on the worker thread; returns a pymodbus response or a value."""

SendJob = Callable[[ModbusBaseSyncClient], Any]
"""First half of an inline exchange: sends the request, returns what the second needs."""

ReceiveJob = Callable[[ModbusBaseSyncClient, Any], Any]
"""Second half of an inline exchange: ``(client, what the send returned) -> value``."""


@dataclass(frozen=True)
class Batch:
    """Several requests handed to the link as one job, each answered or not on its own.

    The link runs them in order on one connection and accounts each as a job of its own
    (answer timeouts, the count of unanswered requests, the reconnection), so that one
    silent unit behind a gateway fails only its own requests while a device that went
    silent is seen as one. The outcome's value is the list of each request's
    :class:`Outcome`. Only the first request may open the connection: once it is lost
    (or dropped after :data:`TIMEOUTS_BEFORE_RECONNECT` unanswered requests) the rest
    fail at once as ``DISCONNECTED``, and the next job reconnects.

    ``targets`` names the unit id each request is for (or is empty): on the virtual
    clock the longer wait for a host stall is then given per unit, to a unit that
    answered its last request, so that a gateway's dead target costs its timeout
    per request, not the stall allowance.
    """

    jobs: tuple[Job, ...]
    targets: tuple[int, ...] = ()


TIMEOUTS_BEFORE_RECONNECT = 3
"""Consecutive unanswered requests after which the connection is dropped and reopened
(a device or gateway that lost the session answers again only on a new one)."""


class Failure(Enum):
    """Why an exchange gave no usable answer."""

    TIMEOUT = "timeout"
    """No answer within the timeout."""
    EXCEPTION = "exception"
    """The device answered with a Modbus exception response."""
    DISCONNECTED = "disconnected"
    """No connection (refused, closed by the peer, or waiting to reconnect)."""
    BUSY = "busy"
    """The previous exchange is still running."""
    PROTOCOL = "protocol"
    """A malformed or unexpected answer, or a local error."""


@dataclass
class Outcome:
    """Result of one job.

    Attributes
    ----------
    value
        What the job returned (a pymodbus response, or the job's own value) when ok.
    failure
        None when ok.
    message
        Human-readable reason on failure.
    exception_code
        Modbus exception code (1 = illegal function, 2 = illegal address, ...) for
        ``Failure.EXCEPTION``.
    duration_ms
        Real time the job took on the worker (ms).
    """

    value: Any = None
    failure: Failure | None = None
    message: str = ""
    exception_code: int = 0
    duration_ms: float = 0.0

    @property
    def ok(self) -> bool:
        """True when the job completed with an answer."""
        return self.failure is None


class ExchangeError(Exception):
    """Raised inside a job to fail it with a given :class:`Failure` (never leaves the link)."""

    def __init__(self, failure: Failure, message: str, exception_code: int = 0) -> None:
        super().__init__(message)
        self.failure = failure
        self.exception_code = exception_code


def checked(response: Any, what: str) -> Any:
    """Return a pymodbus response, or raise :class:`ExchangeError` for an error response.

    Parameters
    ----------
    response
        What a pymodbus client call returned.
    what
        Description of the request for the message (``"read input registers 0..24"``).
    """
    if response is None:
        raise ExchangeError(Failure.PROTOCOL, f"{what}: no response object")
    if response.isError():
        code = int(getattr(response, "exception_code", 0) or 0)
        name = _EXCEPTION_NAMES.get(code, "unknown")
        raise ExchangeError(Failure.EXCEPTION, f"{what}: exception response {code} ({name})", code)
    return response


def send_request(client: ModbusBaseSyncClient, request: ModbusPDU) -> ModbusPDU:
    """Send ``request`` without waiting for the answer (first half of ``client.execute``).

    Mirrors pymodbus' ``sync_execute`` up to the send: connect check, next transaction
    id, framing. Returns the request, for :func:`receive_response`.

    Raises
    ------
    ConnectionException
        When the client is not connected and cannot connect.
    """
    if not client.connect():
        raise ConnectionException(f"Failed to connect[{client!s}]")
    transaction = client.transaction
    request.transaction_id = transaction.getNextTID()
    transaction.pdu_send(request)
    return request


LATE_WINDOW = 16
"""A reply whose transaction id is one of this many before the request's is a late
answer to an earlier, timed-out request: skipped. Any other mismatch is a fault."""


def _is_late(tid: int, expected: int) -> bool:
    behind = (expected - tid) & 0xFFFF
    return 0 < behind <= LATE_WINDOW


def receive_response(client: ModbusBaseSyncClient, request: ModbusPDU,
                     retries: int) -> ModbusPDU:
    """Wait for the answer to a request sent by :func:`send_request` (second half).

    Each attempt waits the client's timeout; an unanswered request is sent again up to
    ``retries`` times, as pymodbus' ``sync_execute`` does. Frames are taken whatever
    their unit and transaction id (pymodbus would drop a mismatch silently and let the
    request time out): a late answer to an earlier request is skipped, any other
    mismatch is a protocol fault.

    Raises
    ------
    ModbusIOException
        When no answer arrived.
    ExchangeError
        ``Failure.PROTOCOL`` for an answer of another device or transaction.
    """
    transaction = client.transaction
    rtu = request.transaction_id == 0
    for attempt in range(retries + 1):
        if attempt:
            transaction.pdu_send(request)
        response: ModbusPDU | None = None
        while True:
            try:
                frame = transaction.sync_get_response(0, 0)
            except TimeoutError:
                break
            if (not rtu and frame.transaction_id != request.transaction_id
                    and _is_late(frame.transaction_id, request.transaction_id)):
                continue
            response = frame
            break
        if response is None:
            continue
        transaction.count_until_disconnect = transaction.max_until_disconnect
        if response.dev_id != request.dev_id and request.dev_id != 0:
            raise ExchangeError(
                Failure.PROTOCOL, f"answer from unit id {response.dev_id} to a request "
                f"for unit id {request.dev_id}")
        if not rtu and response.transaction_id != request.transaction_id:
            raise ExchangeError(
                Failure.PROTOCOL, f"answer with transaction id {response.transaction_id} "
                f"to request {request.transaction_id}")
        response.retries = attempt
        return response
    transaction.count_until_disconnect -= 1
    raise ModbusIOException(f"No response received after {retries} retries",
                            function_code=request.function_code)


def exchange(client: ModbusBaseSyncClient, request: ModbusPDU, retries: int) -> ModbusPDU:
    """Send ``request`` and wait for its checked answer (both halves, one thread)."""
    return receive_response(client, send_request(client, request), retries)


_EXCEPTION_NAMES = {
    1: "illegal function",
    2: "illegal data address",
    3: "illegal data value",
    4: "server device failure",
    5: "acknowledge",
    6: "server device busy",
    8: "memory parity error",
    10: "gateway path unavailable",
    11: "gateway target failed to respond",
}


VIRTUAL_CLOCK_ANSWER_S = 1.0
"""Least real time (s) a device that answered its last request gets for the next
answer on the virtual clock (a host stall, not the device, is the likely cause: 0.25 s
was too short for a CI machine loaded by the suite itself, 4 timeouts in a 3 s run)."""

BLOCKING_ANSWER_S = 1.0
"""Least real time (s) a device gets to answer an exchange of :meth:`ModbusLink.run_blocking`
(the first read when a driver opens, tools): commissioning is not the cycle, and a busy
or slow host must not make a start-up fail that a cycle would have survived."""


class ModbusLink:
    """One client, one worker thread, one job in flight.

    Parameters
    ----------
    client
        A created, not yet connected pymodbus sync client (see ``transport.make_client``).
    reconnect_ms
        Least interval between two connection attempts (ms).
    name
        Thread name suffix and message prefix (the device).
    """

    def __init__(self, client: ModbusBaseSyncClient, reconnect_ms: float, name: str) -> None:
        self._client = client
        self._reconnect_s = reconnect_ms / 1000.0
        self.name = name
        lock = threading.RLock()
        self._cond = threading.Condition(lock)
        # The worker waits for jobs on its own condition (same lock), so that an
        # outcome wakes only who waits for it, and a job only the worker.
        self._work = threading.Condition(lock)
        self._job: Job | Batch | None = None
        self._outcome: Outcome | None = None
        self._in_flight = False
        self._stop = False
        self._thread: threading.Thread | None = None
        self._last_attempt_s = float("-inf")
        self._consecutive_timeouts = 0
        self.connected = False
        self.reconnects = 0
        self._ever_connected = False
        # Inline exchange sent, answer not yet received: (receive, token, ms so far).
        self._inline: tuple[ReceiveJob, Any, float] | None = None
        # Per-attempt answer timeouts (s): as configured, and for a device that
        # answered its last request on the virtual clock (see use_virtual_clock).
        self._attempt_s = float(getattr(client.comm_params, "timeout_connect", 0.0) or 0.0)
        self._trusted_attempt_s = self._attempt_s
        self._answered_last = True
        self._blocking = False  # a run_blocking exchange: BLOCKING_ANSWER_S per attempt
        # Units of a batch whose last request went unanswered (see Batch.targets).
        self._silent_targets: set[int] = set()

    def use_virtual_clock(self, bound_s: float) -> None:
        """Give a device that answered its last request a longer real-time wait.

        Parameters
        ----------
        bound_s
            How long (s, real time) the virtual-clock cycle waits for the answer; the
            wait per attempt becomes ``min(VIRTUAL_CLOCK_ANSWER_S, bound_s / 2)`` when
            that is longer than the configured one.
        """
        self._trusted_attempt_s = max(self._attempt_s, min(VIRTUAL_CLOCK_ANSWER_S, bound_s / 2))

    def exchange_budget_s(self, timeout_s: float) -> float:
        """How long (s) to wait for an exchange whose configured bound is ``timeout_s``:
        stretched as the attempts are (see :meth:`use_virtual_clock`)."""
        if not self._answered_last or self._attempt_s <= 0.0:
            return timeout_s
        return timeout_s * self._trusted_attempt_s / self._attempt_s

    def start(self) -> None:
        """Start the worker thread (idempotent)."""
        if self._thread is not None:
            return
        self._stop = False
        self._thread = threading.Thread(
            target=self._run, name=f"modbus-link-{self.name}", daemon=True
        )
        self._thread.start()

    def stop(self, join_timeout_s: float = 5.0) -> None:
        """Stop the worker, close the client; safe to call more than once."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()
            self._work.notify_all()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(join_timeout_s)
        self._inline = None
        self._close_client()

    # -- cycle side ---------------------------------------------------------------

    def submit(self, job: Job | Batch, blocking: bool = False) -> bool:
        """Hand a job (or a :class:`Batch`) to the worker without waiting.

        ``blocking``: an exchange of :meth:`run_blocking` (each answer may take up to
        :data:`BLOCKING_ANSWER_S`).

        Returns
        -------
        bool
            False when the previous job is still in flight (the job is dropped) or the
            link is stopped.
        """
        with self._cond:
            if self._in_flight or self._stop or self._thread is None:
                return False
            self._job = job
            self._blocking = blocking
            self._outcome = None
            self._in_flight = True
            self._work.notify()
            return True

    def take(self, wait_s: float = 0.0) -> Outcome | None:
        """The outcome of the last submitted job, waiting at most ``wait_s`` (s).

        Returns None when nothing was submitted since the last take, or when the job
        is still running after ``wait_s`` (it keeps running; its outcome is taken
        later or dropped at the next successful take).
        """
        if wait_s > 0.0:
            self.finish_inline()
        deadline = time.monotonic() + max(wait_s, 0.0)
        with self._cond:
            while self._outcome is None and self._in_flight:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._cond.wait(remaining)
            outcome, self._outcome = self._outcome, None
            return outcome

    def wait_idle(self, wait_s: float) -> bool:
        """Wait at most ``wait_s`` (s) until no job is in flight, keeping its outcome.

        Returns
        -------
        bool
            False when a job is still running after ``wait_s``.
        """
        if wait_s > 0.0:
            self.finish_inline()
        deadline = time.monotonic() + max(wait_s, 0.0)
        with self._cond:
            while self._in_flight:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(remaining)
            return True

    @property
    def in_flight(self) -> bool:
        """True while a submitted job has not produced its outcome."""
        with self._cond:
            return self._in_flight

    def run_blocking(self, job: Job | Batch, wait_s: float) -> Outcome:
        """Submit and wait (for ``open()`` and tools, never the cycle of a running task)."""
        if not self.submit(job, blocking=True):
            return Outcome(
                failure=Failure.BUSY, message=f"{self.name}: previous exchange still running"
            )
        wait_s = max(wait_s, BLOCKING_ANSWER_S + 0.5)
        outcome = self.take(wait_s)
        if outcome is None:
            return Outcome(
                failure=Failure.TIMEOUT,
                message=f"{self.name}: no answer within {wait_s * 1000:.1f} ms",
            )
        return outcome

    # -- inline exchange (cycle thread) -------------------------------------------

    def send_inline(self, send: SendJob, receive: ReceiveJob) -> bool:
        """Send a request from the caller's thread; :meth:`finish_inline` gets the answer.

        For the virtual clock, whose cycle waits for the answer anyway. Counts as the
        job in flight (a :meth:`submit` in between is refused); a failure of the send
        (no connection, ...) is the outcome at once. The outcome is taken as usual.

        Returns
        -------
        bool
            False when a job is already in flight or the link is stopped.
        """
        with self._cond:
            if self._in_flight or self._stop or self._thread is None:
                return False
            self._in_flight = True
            self._outcome = None
        t0 = time.perf_counter()
        outcome = self._execute_timed(send, answer=False)
        ms = (time.perf_counter() - t0) * 1000.0
        if outcome.ok:
            self._inline = (receive, outcome.value, ms)
        else:
            outcome.duration_ms = ms
            self._finish(outcome)
        return True

    @property
    def inline_pending(self) -> bool:
        """True while an inline request waits for :meth:`finish_inline`."""
        return self._inline is not None

    def finish_inline(self) -> None:
        """Receive the answer of the inline request, if any, on the caller's thread.

        Bounded by the client's timeout per attempt (the device's ``timeout_ms`` in
        all); the outcome is then taken with :meth:`take`.
        """
        pending, self._inline = self._inline, None
        if pending is None:
            return
        receive, token, sent_ms = pending
        t0 = time.perf_counter()
        outcome = self._execute_timed(lambda client: receive(client, token), connect=False)
        outcome.duration_ms = sent_ms + (time.perf_counter() - t0) * 1000.0
        self._finish(outcome)

    def _finish(self, outcome: Outcome) -> None:
        with self._cond:
            self._outcome = outcome
            self._in_flight = False
            # run_blocking's longer wait is its job's: not the inline exchanges' after it.
            self._blocking = False
            self._cond.notify_all()

    # -- worker side --------------------------------------------------------------

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._stop:
                    self._work.wait()
                if self._stop:
                    self._in_flight = False
                    self._cond.notify_all()
                    return
                job, self._job = self._job, None
            assert job is not None
            self._finish(self._execute(job))

    def _execute(self, job: Job | Batch) -> Outcome:
        if not isinstance(job, Batch):
            return self._execute_one(job)
        t0 = time.perf_counter()
        # Only the first request may (re)open the connection (see Batch).
        targets: tuple[int | None, ...] = job.targets or (None,) * len(job.jobs)
        outcome = Outcome(value=[self._execute_one(j, connect=k == 0, target=t)
                                 for k, (j, t) in enumerate(zip(job.jobs, targets,
                                                                strict=True))])
        outcome.duration_ms = (time.perf_counter() - t0) * 1000.0
        return outcome

    def _execute_one(self, job: Job, connect: bool = True,
                     target: int | None = None) -> Outcome:
        t0 = time.perf_counter()
        outcome = self._execute_timed(job, connect, target=target)
        outcome.duration_ms = (time.perf_counter() - t0) * 1000.0
        return outcome

    def _execute_timed(self, job: Job, connect: bool = True, answer: bool = True,
                       target: int | None = None) -> Outcome:
        """Run ``job`` and map its errors; ``connect=False`` fails at once when not
        connected (the answer half of an inline exchange), ``answer=False`` for a job
        that only sent (it says nothing about the device answering); ``target``: the
        unit of a batch's request (see :class:`Batch`)."""
        if not self.connected and (not connect or not self._connect()):
            return Outcome(failure=Failure.DISCONNECTED, message=f"{self.name}: not connected")
        trusted = (self._answered_last if target is None
                   else target not in self._silent_targets)
        attempt_s = self._trusted_attempt_s if trusted else self._attempt_s
        with self._cond:
            blocking = self._blocking
        self._set_attempt_timeout(max(attempt_s, BLOCKING_ANSWER_S) if blocking else attempt_s)
        try:
            value = job(self._client)
        except ExchangeError as err:
            if err.failure is Failure.TIMEOUT:
                return self._timed_out(str(err), target)
            self._answered(target)
            return Outcome(failure=err.failure, message=str(err), exception_code=err.exception_code)
        except ConnectionException as err:
            self._close_client()
            return Outcome(
                failure=Failure.DISCONNECTED, message=f"{self.name}: connection lost: {err}"
            )
        except ModbusIOException as err:
            # pymodbus raises ModbusIOException for "no response received".
            return self._timed_out(f"{self.name}: no answer: {err}", target)
        except ModbusException as err:
            self._close_client()
            return Outcome(failure=Failure.PROTOCOL, message=f"{self.name}: {err}")
        except OSError as err:
            self._close_client()
            return Outcome(failure=Failure.DISCONNECTED, message=f"{self.name}: {err}")
        except Exception as err:  # the worker must survive any job error
            return Outcome(
                failure=Failure.PROTOCOL, message=f"{self.name}: {type(err).__name__}: {err}"
            )
        if answer:
            self._answered(target)
        if not getattr(self._client, "connected", True):
            # pymodbus closes the socket itself when the peer closed it.
            self._close_client()
        return Outcome(value=value)

    def _set_attempt_timeout(self, timeout_s: float) -> None:
        # pymodbus reads the timeout at each receive, from the client's parameters
        # (socket wait) and from its transaction manager's copy (deadline).
        if self._client.comm_params.timeout_connect == timeout_s:
            return
        self._client.comm_params.timeout_connect = timeout_s
        transaction = getattr(self._client, "transaction", None)
        if transaction is not None:
            transaction.comm_params.timeout_connect = timeout_s

    def _answered(self, target: int | None) -> None:
        self._consecutive_timeouts = 0
        self._answered_last = True
        if target is not None:
            self._silent_targets.discard(target)

    def _timed_out(self, message: str, target: int | None = None) -> Outcome:
        self._answered_last = False
        if target is not None:
            self._silent_targets.add(target)
        self._consecutive_timeouts += 1
        if self._consecutive_timeouts >= TIMEOUTS_BEFORE_RECONNECT:
            self._consecutive_timeouts = 0
            self._close_client()
            message += (f" (connection dropped after {TIMEOUTS_BEFORE_RECONNECT} "
                        "unanswered requests; reopened by the next exchange)")
        return Outcome(failure=Failure.TIMEOUT, message=message)

    def _connect(self) -> bool:
        now = time.monotonic()
        if now - self._last_attempt_s < self._reconnect_s:
            return False
        self._last_attempt_s = now
        try:
            ok = bool(self._client.connect())
        except Exception:  # pymodbus logs and returns False for socket errors; be defensive
            ok = False
        if ok:
            self.connected = True
            self._consecutive_timeouts = 0
            if self._ever_connected:
                self.reconnects += 1
            self._ever_connected = True
        return ok

    def _close_client(self) -> None:
        if self.connected:
            # The first attempt after a loss is immediate (the peer may be back at
            # once, e.g. a restarted server); later ones wait reconnect_ms.
            self._last_attempt_s = float("-inf")
        self.connected = False
        # Closing a broken socket may raise; it is gone either way.
        closer: Callable[[], None] = self._client.close
        with contextlib.suppress(Exception):
            closer()

    def connect_now(self) -> None:
        """Connect from the caller's thread before the worker starts (``open()``).

        Raises
        ------
        DriverError
            When the device cannot be reached.
        """
        self._last_attempt_s = float("-inf")
        if not self._connect():
            raise DriverError(f"{self.name}: cannot connect")
