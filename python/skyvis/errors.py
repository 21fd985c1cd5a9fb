# SPDX-License-Identifier: BSD-3-Clause
"""Exceptions of the Python layer (the C++ core itself never throws)."""


class SkyvisError(Exception):
    """Base class of every skyvis error."""


class SourceError(SkyvisError):
    """An input cannot be opened or read (missing path, directory, permission, no UBX data)."""


class ParseError(SkyvisError):
    """Raised by replay(on_error="raise") when the stream holds damaged or undecodable frames."""


class SkyPointSourceError(SkyvisError, ValueError):
    """A side input of the skymask (Engine.set_sky_point_source) failed; the cause is chained."""


class SerialLost(SkyvisError):
    """A serial port disappeared and did not come back within the reconnect window."""
