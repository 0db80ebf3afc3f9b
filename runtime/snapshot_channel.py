"""Snapshots of the process image in shared memory, for readers in other processes.

The cycle thread publishes each snapshot with one serialization (``pickle``, protocol
5) and one copy into a shared-memory block; readers in other processes (the HMI, and
every later communication server) copy it out without ever making the writer wait.

Layout of the block (all integers little-endian uint64)::

    [0:8]    published count n (the latest complete slot is n % 2)
    [8:64]   reserved
    slot k (k = 0, 1) at 64 + k * (16 + capacity):
        [0:8]   sequence (odd while the writer is inside the slot)
        [8:16]  payload length (bytes)
        [16:..] payload

The writer alternates between the two slots and bumps a slot's sequence before and
after writing it (a seqlock); a reader takes the latest complete slot, copies it, and
retries when the sequence moved underneath it. With two slots a reader is overtaken
only when it is slower than two publications (100 ms at the default interval), so
retries are rare and bounded.

Pickled data flows only from the trusted PLC process to the children it started;
nothing a child sends back is unpickled (see ``hmi.comm.protocol``).
"""

from __future__ import annotations

import contextlib
import pickle
import struct
import threading
from multiprocessing import shared_memory
from typing import Any

from runtime.errors import PlcError

HEADER_BYTES = 64
SLOT_HEADER_BYTES = 16
MIN_CAPACITY_BYTES = 256 * 1024
"""Smallest payload room per slot; a grown snapshot beyond it is not published."""
READ_RETRIES = 50

_U64 = struct.Struct("<Q")
_U64X2 = struct.Struct("<QQ")


def capacity_for(example: Any) -> int:
    """Payload room per slot for snapshots like ``example``: 8x its size, at least 256 KiB.

    Strings and lists may grow between cycles; the margin keeps the block fixed for the
    life of the run.
    """
    size = len(pickle.dumps(example, protocol=5))
    return max(MIN_CAPACITY_BYTES, 8 * size)


class SnapshotWriter:
    """Owner of the shared block; :meth:`publish` is called on the cycle thread.

    Parameters
    ----------
    capacity
        Payload bytes per slot.

    Attributes
    ----------
    name
        Name of the block, handed to :class:`SnapshotReader` in another process.
    published
        Snapshots written.
    too_large
        Snapshots dropped because they did not fit (counted, never raised).
    last_bytes
        Size of the last payload (bytes).
    """

    def __init__(self, capacity: int = MIN_CAPACITY_BYTES) -> None:
        if capacity <= 0:
            raise ValueError(f"expected a positive capacity, found {capacity}")
        self.capacity = capacity
        size = HEADER_BYTES + 2 * (SLOT_HEADER_BYTES + capacity)
        self._shm = shared_memory.SharedMemory(create=True, size=size)
        buf = self._shm.buf
        assert buf is not None  # a block just created is mapped
        buf[:HEADER_BYTES] = bytes(HEADER_BYTES)
        self._buf: memoryview | None = buf
        self.name = self._shm.name
        self.published = 0
        self.too_large = 0
        self.last_bytes = 0
        self._seq = [0, 0]
        # Only between publish() and close(), which may run on different threads.
        self._closing = threading.Lock()

    def publish(self, snapshot: Any) -> bool:
        """Serialize ``snapshot`` into the next slot; False when it did not fit.

        Never blocks: readers do not hold anything the writer waits for, and a
        concurrent :meth:`close` makes it skip rather than wait.
        """
        if not self._closing.acquire(blocking=False):
            return False
        try:
            return self._publish(snapshot)
        finally:
            self._closing.release()

    def _publish(self, snapshot: Any) -> bool:
        buf = self._buf
        if buf is None:
            return False
        data = pickle.dumps(snapshot, protocol=5)
        n = len(data)
        if n > self.capacity:
            self.too_large += 1
            return False
        slot = (self.published + 1) % 2
        base = HEADER_BYTES + slot * (SLOT_HEADER_BYTES + self.capacity)
        seq = self._seq[slot] + 1  # odd: inside
        _U64.pack_into(buf, base, seq)
        _U64.pack_into(buf, base + 8, n)
        start = base + SLOT_HEADER_BYTES
        buf[start:start + n] = data
        self._seq[slot] = seq + 1  # even: complete
        _U64.pack_into(buf, base, seq + 1)
        self.published += 1
        _U64.pack_into(buf, 0, self.published)
        self.last_bytes = n
        return True

    def close(self) -> None:
        """Release and unlink the block (idempotent); readers keep their mapping."""
        with self._closing:
            if self._buf is None:
                return
            self._buf.release()
            self._buf = None
        self._shm.close()
        with contextlib.suppress(FileNotFoundError):
            self._shm.unlink()


class SnapshotReader:
    """A reader of a :class:`SnapshotWriter`'s block, in any process.

    Parameters
    ----------
    name
        :attr:`SnapshotWriter.name`.

    Raises
    ------
    runtime.errors.PlcError
        No such block (the writer has gone).
    """

    def __init__(self, name: str) -> None:
        try:
            self._shm = shared_memory.SharedMemory(name=name, create=False)
        except FileNotFoundError as err:
            raise PlcError(f"no snapshot block {name!r}: the PLC process has gone") from err
        buf = self._shm.buf
        assert buf is not None  # a block just attached is mapped
        self._buf: memoryview | None = buf
        size = len(buf)
        self.capacity = (size - HEADER_BYTES) // 2 - SLOT_HEADER_BYTES
        self._cached_count = -1
        self._cached: Any = None
        self.retries = 0
        """Reads that had to start again because the writer overtook them."""

    @property
    def count(self) -> int:
        """Snapshots published so far (0 before the first)."""
        if self._buf is None:
            return 0
        return int(_U64.unpack_from(self._buf, 0)[0])

    def read(self) -> Any | None:
        """The latest snapshot, or None before the first; cached until a newer one.

        Raises
        ------
        runtime.errors.PlcError
            The writer kept overtaking the read (it never settles).
        """
        buf = self._buf
        if buf is None:
            raise PlcError("the snapshot reader is closed")
        for _ in range(READ_RETRIES):
            count = int(_U64.unpack_from(buf, 0)[0])
            if count == 0:
                return None
            if count == self._cached_count:
                return self._cached
            base = HEADER_BYTES + (count % 2) * (SLOT_HEADER_BYTES + self.capacity)
            seq, n = _U64X2.unpack_from(buf, base)
            if seq % 2 or n > self.capacity:
                self.retries += 1
                continue
            start = base + SLOT_HEADER_BYTES
            data = bytes(buf[start:start + n])
            if _U64.unpack_from(buf, base)[0] != seq:
                self.retries += 1
                continue
            try:
                snapshot = pickle.loads(data)
            except Exception:  # torn by a writer the sequence check did not catch
                self.retries += 1
                continue
            self._cached, self._cached_count = snapshot, count
            return snapshot
        raise PlcError(f"snapshot read overtaken {READ_RETRIES} times in a row")

    def close(self) -> None:
        """Release the mapping (idempotent)."""
        if self._buf is None:
            return
        self._buf.release()
        self._buf = None
        self._shm.close()
