"""A minimal Modbus TCP (MBAP) frame server: threads, framing, one handler per request.

Written from the Modbus messaging-on-TCP specification. The handler gets the unit id
and the request PDU and returns the response PDU (or None: no answer). It runs on the
server's connection threads, never on the PLC's cycle thread.
"""

from __future__ import annotations

import socket
import struct
import threading
from collections.abc import Callable

Handler = Callable[[int, bytes], bytes | None]
"""``(unit id, request PDU) -> response PDU`` or None for no answer."""

MAX_CONNECTIONS = 8
"""Connections served at once; more are closed at accept (bounded threads)."""


class MbapServer:
    """Listen on ``host:port`` (port 0: a free one) and serve ``handler``.

    Raises
    ------
    OSError
        From :meth:`start` when the address cannot be bound.
    """

    def __init__(self, handler: Handler, host: str = "127.0.0.1", port: int = 0) -> None:
        self.handler = handler
        self.host = host
        self.port = port
        self._sock: socket.socket | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._accept: threading.Thread | None = None

    def start(self) -> int:
        """Bind, listen and start accepting; returns the bound port."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, self.port))
        except OSError:
            sock.close()
            raise
        sock.listen(MAX_CONNECTIONS)
        sock.settimeout(0.05)
        self._sock = sock
        self.port = int(sock.getsockname()[1])
        self._stop.clear()
        self._accept = threading.Thread(target=self._serve, name="modbus-server", daemon=True)
        self._accept.start()
        return self.port

    def stop(self) -> None:
        """Stop accepting, end every connection thread, close the socket (idempotent)."""
        self._stop.set()
        if self._accept is not None:
            self._accept.join(2.0)
            self._accept = None
        for t in self._threads:
            t.join(2.0)
        self._threads = []
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def _serve(self) -> None:
        assert self._sock is not None
        while not self._stop.is_set():
            try:
                conn, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self._threads = [t for t in self._threads if t.is_alive()]
            if len(self._threads) >= MAX_CONNECTIONS:
                conn.close()
                continue
            t = threading.Thread(target=self._connection, args=(conn,),
                                 name="modbus-server-conn", daemon=True)
            self._threads.append(t)
            t.start()

    def _connection(self, conn: socket.socket) -> None:
        conn.settimeout(0.05)
        buf = b""
        with conn:
            while not self._stop.is_set():
                try:
                    chunk = conn.recv(512)
                except TimeoutError:
                    continue
                except OSError:
                    return
                if not chunk:
                    return
                buf += chunk
                while len(buf) >= 7:
                    tid, proto, length, unit = struct.unpack(">HHHB", buf[:7])
                    if proto != 0 or not 2 <= length <= 254:
                        return  # not Modbus: drop the connection
                    if len(buf) < 6 + length:
                        break
                    pdu, buf = buf[7:6 + length], buf[6 + length:]
                    reply = self.reply(tid, unit, pdu)
                    if reply is None:
                        continue
                    try:
                        conn.sendall(reply)
                    except OSError:
                        return

    def reply(self, tid: int, unit: int, pdu: bytes) -> bytes | None:
        """The whole response frame (MBAP header + PDU) to one request, or None.

        Calls the handler; a server that must shape the header itself (a simulator
        answering with a wrong transaction id) overrides this.
        """
        body = self.handler(unit, pdu)
        return None if body is None else frame(tid, unit, body)


def frame(tid: int, unit: int, pdu: bytes) -> bytes:
    """An MBAP frame: transaction id, protocol 0, length, unit id, then the PDU."""
    return struct.pack(">HHHB", tid, 0, len(pdu) + 1, unit) + pdu
