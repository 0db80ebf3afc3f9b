"""One exception tree for the whole PLC.

Vendor errors (python-can, canopen, pymodbus, PyYAML, OS) are wrapped in one of these
with ``raise ... from err`` so that callers handle a single family.
"""

from __future__ import annotations

import errno


class PlcError(Exception):
    """Base of every error raised on purpose by this project."""


class ConfigError(PlcError):
    """A project, a ``--set`` override or a calibration file is invalid.

    Parameters
    ----------
    issues
        One entry per problem, each already formatted as
        ``FILE:LINE:COL: key.path: message``.
    """

    def __init__(self, issues: list[str]) -> None:
        self.issues = list(issues)
        super().__init__("\n".join(self.issues) if self.issues else "invalid configuration")


class DriverError(PlcError):
    """A fieldbus device could not be opened, read or written."""


class DriverTimeout(DriverError, TimeoutError):
    """A device did not answer within its configured timeout."""


class StateError(PlcError):
    """A lifecycle command was given in a state that does not accept it."""


class BindingError(PlcError):
    """A function block port or a driver channel cannot be bound to a variable."""


class NonFiniteOutputError(PlcError):
    """A block wrote NaN or an infinity to an output variable declared finite."""


class OutOfRangeError(PlcError, ValueError):
    """A value of the right type lies outside the declared limits or the type's range.

    A ``ValueError`` too, so that callers that only tell "value refused" keep working;
    servers that report the two apart (OPC UA's BadOutOfRange vs BadTypeMismatch)
    catch this one first.
    """


class AddressInUse(PlcError):
    """A TCP address that a server or a simulated device needs is taken (another
    ``plc run`` of the same project, another program). Its message names the address,
    what wanted it and the key or option that moves it; ``plc`` exits 2."""


def is_address_in_use(err: BaseException) -> bool:
    """Whether ``err``, or an exception it was raised from, is EADDRINUSE."""
    seen: BaseException | None = err
    for _ in range(8):  # a short chain: __cause__ / __context__ of wrapped errors
        if seen is None:
            return False
        if isinstance(seen, OSError) and seen.errno == errno.EADDRINUSE:
            return True
        seen = seen.__cause__ or seen.__context__
    return False

