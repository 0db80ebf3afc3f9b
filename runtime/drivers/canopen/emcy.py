"""EMCY (CiA 301 emergency) frames: decoding and the names of the error-code classes."""

from __future__ import annotations

from dataclasses import dataclass

EMCY_COB_BASE = 0x080

# Error codes of CiA 301 table 21 and CiA 402-2 annex, most specific first: a code is
# named by the longest matching prefix (full code, then high byte, then high nibble).
_NAMES: dict[int, str] = {
    0x0000: "error reset or no error",
    0x1000: "generic error",
    0x2000: "current",
    0x2100: "current, device input side",
    0x2200: "current inside the device",
    0x2300: "current, device output side",
    0x2310: "continuous over-current",
    0x2320: "short circuit / earth leakage",
    0x3000: "voltage",
    0x3100: "mains voltage",
    0x3200: "voltage inside the device",
    0x3210: "DC link over-voltage",
    0x3220: "DC link under-voltage",
    0x3300: "output voltage",
    0x4000: "temperature",
    0x4100: "ambient temperature",
    0x4200: "device temperature",
    0x4310: "drive excess temperature",
    0x5000: "device hardware",
    0x5400: "power section",
    0x6000: "device software",
    0x6100: "internal software",
    0x6200: "user software",
    0x6300: "data set",
    0x7000: "additional modules",
    0x7100: "power",
    0x7300: "sensor",
    0x7305: "incremental sensor 1 fault",
    0x7500: "communication",
    0x8000: "monitoring",
    0x8100: "communication",
    0x8110: "CAN overrun (objects lost)",
    0x8120: "CAN in error passive mode",
    0x8130: "life guard or heartbeat error",
    0x8140: "recovered from bus off",
    0x8150: "CAN-ID collision",
    0x8200: "protocol error",
    0x8210: "PDO not processed due to length error",
    0x8220: "PDO length exceeded",
    0x8230: "DAM MPDO not processed, destination object not available",
    0x8240: "unexpected SYNC data length",
    0x8250: "RPDO timeout",
    0x8300: "torque control",
    0x8400: "velocity speed controller",
    0x8500: "position controller",
    0x8600: "positioning controller",
    0x8611: "following error",
    0x8612: "reference limit",
    0x8700: "sync controller",
    0x9000: "external error",
    0xF000: "additional functions",
    0xFF00: "device specific",
}


def error_code_name(code: int) -> str:
    """Name of an EMCY / 0x603F error code's class, e.g. 0x8611 -> "following error"."""
    for key in (code, code & 0xFFF0, code & 0xFF00, code & 0xF000):
        name = _NAMES.get(key)
        if name is not None:
            return name
    return "unknown error class"


@dataclass(frozen=True)
class EmcyMessage:
    """One decoded emergency frame.

    Attributes
    ----------
    node_id
        Sender (from the COB-ID).
    error_code
        Emergency error code (UINT16).
    error_register
        Value of 0x1001 at the time of the error (UINT8 bit field).
    manufacturer
        Manufacturer-specific bytes (up to 5).
    """

    node_id: int
    error_code: int
    error_register: int
    manufacturer: bytes

    @property
    def is_reset(self) -> bool:
        """True for "error reset / no error" (code 0x0000)."""
        return self.error_code == 0

    @property
    def class_name(self) -> str:
        """Name of the error-code class."""
        return error_code_name(self.error_code)

    def describe(self) -> str:
        """One line for fault messages."""
        mfr = self.manufacturer.hex(" ") if self.manufacturer else "-"
        return (f"EMCY 0x{self.error_code:04X} ({self.class_name}) from node {self.node_id}, "
                f"error register 0x{self.error_register:02X}, manufacturer bytes {mfr}")


def decode_emcy(node_id: int, data: bytes | bytearray) -> EmcyMessage | None:
    """Decode an EMCY frame's data; None when shorter than the 3 mandatory bytes."""
    if len(data) < 3:
        return None
    code = int.from_bytes(data[0:2], "little")
    return EmcyMessage(node_id, code, data[2], bytes(data[3:8]))


def encode_emcy(error_code: int, error_register: int, manufacturer: bytes = b"") -> bytes:
    """The 8 data bytes of an EMCY frame (manufacturer bytes zero-padded to 5)."""
    if len(manufacturer) > 5:
        raise ValueError(f"expected at most 5 manufacturer bytes, found {len(manufacturer)}")
    return (error_code.to_bytes(2, "little") + bytes((error_register & 0xFF,))
            + manufacturer.ljust(5, b"\x00"))


@dataclass(frozen=True)
class EmcyRecord:
    """One EMCY as kept in a node's history.

    Attributes
    ----------
    time_s
        PLC clock time of the cycle that latched it (s).
    message
        The decoded frame.
    """

    time_s: float
    message: EmcyMessage

    def as_dict(self) -> dict[str, object]:
        """JSON-friendly form for the status."""
        m = self.message
        return {"time_s": self.time_s, "error_code": f"0x{m.error_code:04X}",
                "class": m.class_name, "error_register": f"0x{m.error_register:02X}",
                "manufacturer": m.manufacturer.hex(" ")}
