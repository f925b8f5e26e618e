"""Typed failures. Every error a user can cause is one of these, with a message they can act on.

The CLI maps `UserError` subclasses to exit code 2 and prints one line; anything else is a bug.
"""


class SeatandemError(Exception):
    """Base of every seatandem error."""


class UserError(SeatandemError):
    """A mistake in something the user gave us (file, option, configuration). Exit code 2."""


class ConfigError(UserError, ValueError):
    """An invalid configuration or parameter; the message names the key and the value."""


class InputError(UserError, ValueError):
    """Invalid input data (a CSV log, a capture, a JSON line); names the file, row and column."""


class ProtocolError(SeatandemError, ValueError):
    """A device byte stream that does not decode. Decoders raise nothing else."""


class EstimationError(UserError):
    """The data cannot identify what was asked (no excitation, too short, ...)."""


class TransportError(SeatandemError):
    """The network transport failed (cannot open a session, peer lost, ...)."""
