# SPDX-License-Identifier: BSD-3-Clause
"""Live UBX from a serial port (pyserial), with bounded reconnection when the port vanishes."""
from __future__ import annotations

import time
from typing import Callable, Iterator, Optional

import serial

from skyvis.engine import Engine, EpochResult
from skyvis.errors import SerialLost, SourceError

#: u-blox UART default; USB CDC ports ignore the rate.
DEFAULT_BAUDRATE = 38400
#: How long a vanished port may take to come back before we give up [s].
DEFAULT_RECONNECT_S = 30.0
_RETRY_PERIOD_S = 0.5


def _open(port: str, baudrate: int, timeout: float) -> serial.SerialBase:
    # serial_for_url also accepts pyserial URLs such as socket://host:port or rfc2217://.
    return serial.serial_for_url(port, baudrate=baudrate, timeout=timeout)


class SerialStream:
    """Iterate epochs from a serial port. On a lost port: report through ``on_event``, retry for
    ``reconnect_s`` seconds, then flush the pending epoch and raise SerialLost."""

    def __init__(
        self,
        port: str,
        baudrate: int = DEFAULT_BAUDRATE,
        timeout: float = 1.0,
        reconnect_s: float = DEFAULT_RECONNECT_S,
        engine: Optional[Engine] = None,
        on_event: Optional[Callable[[str], None]] = None,
        stop: Optional[Callable[[], bool]] = None,
    ) -> None:
        self.port = port
        self.baudrate = baudrate
        self.timeout = timeout
        self.reconnect_s = reconnect_s
        self.engine = engine or Engine()
        self.on_event = on_event or (lambda message: None)
        self.stop = stop or (lambda: False)
        try:
            self._serial: Optional[serial.SerialBase] = _open(port, baudrate, timeout)
        except (serial.SerialException, OSError, ValueError, OverflowError) as exc:  # Overflow: a huge rate
            raise SourceError(f"cannot open serial port {port}: {exc}") from None
        self.bytes_read = 0

    def close(self) -> None:
        if self._serial is not None:
            self._serial.close()
            self._serial = None

    def _reconnect(self, reason: str) -> bool:
        self.close()
        self.on_event(f"serial port {self.port} lost ({reason}); reconnecting for up to {self.reconnect_s:g} s")
        deadline = time.monotonic() + self.reconnect_s
        while time.monotonic() < deadline and not self.stop():
            try:
                self._serial = _open(self.port, self.baudrate, self.timeout)
                self.on_event(f"serial port {self.port} reconnected")
                return True
            except (serial.SerialException, OSError, ValueError, OverflowError):
                time.sleep(min(_RETRY_PERIOD_S, max(0.0, deadline - time.monotonic())))
        return False

    def __iter__(self) -> Iterator[EpochResult]:
        try:
            while not self.stop():
                try:
                    chunk = self._serial.read(max(1, self._serial.in_waiting or 1024))
                except (serial.SerialException, OSError) as exc:
                    if self._reconnect(str(exc)):
                        continue
                    yield from self.engine.flush()
                    if self.stop():  # asked to end while waiting for the port: not a loss
                        return
                    raise SerialLost(
                        f"serial port {self.port} lost and not back within {self.reconnect_s:g} s"
                    ) from None
                if chunk:
                    self.bytes_read += len(chunk)
                    yield from self.engine.feed(chunk)
            yield from self.engine.flush()
        finally:
            self.close()


def open_serial(
    port: str,
    baudrate: int = DEFAULT_BAUDRATE,
    *,
    timeout: float = 1.0,
    reconnect_s: float = DEFAULT_RECONNECT_S,
    engine: Optional[Engine] = None,
    on_event: Optional[Callable[[str], None]] = None,
    stop: Optional[Callable[[], bool]] = None,
) -> SerialStream:
    """Open a u-blox receiver on ``port`` (device path, COMn, or a pyserial URL) and return an
    iterable of EpochResult. Raises SourceError if the port cannot be opened. ``stop``: called
    before each read; once it returns True the stream ends (the pending epoch flushed)."""
    return SerialStream(port, baudrate, timeout, reconnect_s, engine, on_event, stop)
