"""SDO request channels: acyclic SDO transfers asked for by the program, served off-cycle.

A channel is a set of variables of the master: the program (an ``SdoTransfer`` block)
writes a request number and the object to read or write; the master starts the
transfer on a helper thread at the end of the cycle and publishes the answer at a
later cycle's latch, with the request number as acknowledgement. The cycle never
waits for the transfer (on the virtual clock ``await_inputs`` does, bounded).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from runtime.address import Area
from runtime.iec_types import IecType
from runtime.process_image import ProcessImage, Quality, Variable

REQUEST_FIELDS: dict[str, IecType] = {
    "request": IecType.UDINT, "node_id": IecType.USINT, "index": IecType.UINT,
    "subindex": IecType.USINT, "write": IecType.BOOL, "value": IecType.LINT,
}
"""Written by the program (memory variables: no safe value replaces them in STOP)."""

ANSWER_FIELDS: dict[str, IecType] = {
    "ack": IecType.UDINT, "error": IecType.BOOL, "error_id": IecType.UDINT,
    "result": IecType.LINT,
}
"""Written by the master."""

ABORT_GENERAL = 0x08000000
"""CiA 301 abort code "general error": a node that is absent or not configured."""
ABORT_TIMEOUT = 0x05040000
"""CiA 301 "SDO protocol timed out": the node did not answer."""
ABORT_NO_OBJECT = 0x06020000
"""CiA 301 "object does not exist in the object dictionary" (here: not in the EDS)."""
ABORT_READ_ONLY = 0x06010002
"""CiA 301 "attempt to write a read only object"."""
ABORT_TYPE = 0x06070010
"""CiA 301 "data type does not match": the value does not fit the object."""


def sdo_channel_variables(device: str, channel: str) -> list[Variable]:
    """The variables of channel ``channel`` of ``device``: ``<device>.<channel>.<field>``."""
    out = [Variable(f"{device}.{channel}.{k}", Area.MEMORY, t,
                    description=f"SDO channel {channel}: {k} (written by the program)")
           for k, t in REQUEST_FIELDS.items()]
    out += [Variable(f"{device}.{channel}.{k}", Area.INPUT, t,
                     description=f"SDO channel {channel}: {k} (written by the master)")
            for k, t in ANSWER_FIELDS.items()]
    return out


@dataclass(frozen=True)
class SdoAnswer:
    """The outcome of one request."""

    request: int
    error_id: int = 0
    result: int = 0


@dataclass
class SdoChannel:
    """One channel as the master serves it."""

    name: str
    variables: dict[str, Variable]
    last_request: int = 0
    thread: threading.Thread | None = None
    answer: SdoAnswer | None = None
    served: int = 0
    failed: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)

    @classmethod
    def resolve(cls, image: ProcessImage, device: str, name: str) -> SdoChannel:
        """The channel's variables from the image (declared by the master)."""
        fields = (*REQUEST_FIELDS, *ANSWER_FIELDS)
        return cls(name, {k: image[f"{device}.{name}.{k}"] for k in fields})

    def take_request(self) -> tuple[int, int, int, int, bool, int] | None:
        """A new request (number, node, index, subindex, write, value), or None."""
        v = self.variables
        request = int(v["request"].value)
        busy = self.thread is not None and self.thread.is_alive()
        if request == 0 or request == self.last_request or busy:
            return None
        self.last_request = request
        return (request, int(v["node_id"].value), int(v["index"].value),
                int(v["subindex"].value), bool(v["write"].value), int(v["value"].value))

    def finish(self, answer: SdoAnswer) -> None:
        """Helper thread: the transfer's outcome, published at the next latch."""
        with self.lock:
            self.answer = answer

    def publish(self, now_s: float) -> None:
        """Cycle thread: set the answer variables when an answer came."""
        with self.lock:
            answer, self.answer = self.answer, None
        if answer is None:
            return
        v = self.variables
        v["error"].set(answer.error_id != 0, Quality.GOOD, now_s)
        v["error_id"].set(answer.error_id, Quality.GOOD, now_s)
        if answer.error_id == 0:
            v["result"].set(answer.result, Quality.GOOD, now_s)
            self.served += 1
        else:
            self.failed += 1
        v["ack"].set(answer.request, Quality.GOOD, now_s)
