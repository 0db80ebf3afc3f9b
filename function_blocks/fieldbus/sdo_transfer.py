"""Acyclic SDO read or write from the program, in the IEC style (Execute/Done/Busy/Error).

The block does no I/O: it writes a request into a CANopen master's *SDO channel*
(variables the master declares for each name in its ``sdo_channels`` setting) and
reads the answer from the channel's input variables. The master serves the request
between cycles on a helper thread, so the cycle never waits for the SDO transfer; the
answer arrives some cycles later. Wiring, for channel ``diag`` of device ``bus``::

    inputs:  {Execute: ..., NodeId: 2, Index: 0x603F, SubIndex: 0,
              Ack: bus.diag.ack, ChError: bus.diag.error, ChErrorId: bus.diag.error_id,
              ChResult: bus.diag.result}
    outputs: {Done: ..., Busy: ..., Error: ..., ErrorID: ..., Value: ...,
              Request: bus.diag.request, ReqNode: bus.diag.node_id,
              ReqIndex: bus.diag.index, ReqSub: bus.diag.subindex,
              ReqWrite: bus.diag.write, ReqValue: bus.diag.value}

On the rising edge of ``Execute`` the request is sent (when no transfer of this block
is running); ``Busy`` until the answer; then ``Done`` with ``Value``, or ``Error`` with
``ErrorID`` (the CiA 301 SDO abort code, e.g. 0x06020000 "object does not exist").
``Done`` and ``Error`` stay TRUE while ``Execute`` is TRUE and clear when it falls.
"""

from __future__ import annotations

from runtime.function_block import CycleContext, FunctionBlock, Input, Output
from runtime.iec_types import IecType


class SdoTransfer(FunctionBlock):
    """One SDO upload (``Write`` FALSE) or download (``Write`` TRUE) per Execute edge."""

    Execute = Input[bool](IecType.BOOL, doc="rising edge starts the transfer")
    NodeId = Input[int](IecType.USINT, doc="node id of the target")
    Index = Input[int](IecType.UINT, doc="object index")
    SubIndex = Input[int](IecType.USINT, doc="object subindex")
    Write = Input[bool](IecType.BOOL, doc="download WriteValue instead of uploading")
    WriteValue = Input[int](IecType.LINT, doc="value to download (coded as the EDS type)")
    Ack = Input[int](IecType.UDINT, doc="channel: number of the last request served")
    ChError = Input[bool](IecType.BOOL, doc="channel: the last request failed")
    ChErrorId = Input[int](IecType.UDINT, doc="channel: SDO abort code of the failure")
    ChResult = Input[int](IecType.LINT, doc="channel: value read")

    Done = Output[bool](IecType.BOOL, doc="transfer completed")
    Busy = Output[bool](IecType.BOOL, doc="transfer running")
    Error = Output[bool](IecType.BOOL, doc="transfer failed")
    ErrorID = Output[int](IecType.UDINT, doc="SDO abort code (CiA 301), 0 when none")
    Value = Output[int](IecType.LINT, doc="value read (uploads)")
    Request = Output[int](IecType.UDINT, doc="channel: request number (counts up)")
    ReqNode = Output[int](IecType.USINT, doc="channel: node id")
    ReqIndex = Output[int](IecType.UINT, doc="channel: index")
    ReqSub = Output[int](IecType.USINT, doc="channel: subindex")
    ReqWrite = Output[bool](IecType.BOOL, doc="channel: download")
    ReqValue = Output[int](IecType.LINT, doc="channel: value to download")

    def setup(self) -> None:
        """Clear the edge memory and the request counter."""
        self._prev_execute = False
        self._count = 0

    def call(self, ctx: CycleContext) -> None:
        """Start on the Execute edge, finish when the channel acknowledges."""
        execute = bool(self.Execute)
        if execute and not self._prev_execute and not self.Busy:
            self._count = self._count % 0xFFFFFFFF + 1
            self.Request = self._count
            self.ReqNode, self.ReqIndex, self.ReqSub = (int(self.NodeId), int(self.Index),
                                                        int(self.SubIndex))
            self.ReqWrite, self.ReqValue = bool(self.Write), int(self.WriteValue)
            self.Busy, self.Done, self.Error, self.ErrorID = True, False, False, 0
        if self.Busy and int(self.Ack) == self._count:
            self.Busy = False
            if self.ChError:
                self.Error, self.ErrorID = True, int(self.ChErrorId)
            else:
                self.Done, self.Value = True, int(self.ChResult)
        if not execute and not self.Busy:
            self.Done = False
            self.Error = False
        self._prev_execute = execute
