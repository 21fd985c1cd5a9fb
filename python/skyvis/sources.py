# SPDX-License-Identifier: BSD-3-Clause
"""Opening byte sources: files (plain or gzip, detected by content), stdin, file objects."""
from __future__ import annotations

import gzip
import io
import os
import select
import stat
import sys
import zlib
from typing import BinaryIO, Callable, Optional, Union

from skyvis.errors import SourceError

PathLike = Union[str, "os.PathLike[str]"]
_GZIP_MAGIC = b"\x1f\x8b"


class ByteSource:
    """A readable byte stream plus what is known about its size (for progress)."""

    def __init__(self, stream: BinaryIO, name: str, size: Optional[int], owned: bool) -> None:
        self.stream = stream
        self.name = name
        self.size = size  # bytes on disk (compressed size for .gz), None for pipes
        self._owned = owned
        #: Why a gzip stream ended early (cut short or corrupt), None while it is whole: what was
        #: decompressed before is kept, as for a plain file cut short.
        self.cut: Optional[str] = None
        # Pipes and terminals: return what has arrived instead of waiting for n bytes. Gzip: one
        # inflated block at a time, so a cut stream loses only its last block.
        gz = isinstance(stream, gzip.GzipFile)
        self._read = getattr(stream, "read1", stream.read) if size is None or gz else stream.read

    def read(self, n: int) -> bytes:
        if self.cut is not None:
            return b""
        try:
            return self._read(n)
        except (EOFError, gzip.BadGzipFile, zlib.error) as exc:
            if not isinstance(self.stream, gzip.GzipFile):
                raise SourceError(f"cannot read {self.name}: {exc}") from None
            self.cut = str(exc) or type(exc).__name__
            return b""
        except OSError as exc:
            raise SourceError(f"cannot read {self.name}: {exc}") from None

    def position(self) -> Optional[int]:
        """Bytes consumed from the underlying file (compressed offset for gzip)."""
        raw = getattr(self.stream, "fileobj", None) or self.stream
        try:
            return raw.tell()
        except (OSError, AttributeError, ValueError):
            return None

    def close(self) -> None:
        if self._owned:
            self.stream.close()

    def __enter__(self) -> "ByteSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_source(source: Union[PathLike, BinaryIO], stop: Optional[Callable[[], bool]] = None) -> ByteSource:
    """Open a path ("-" is stdin) or wrap a binary file object. Raises SourceError.

    stop: for stdin and FIFOs, polled while they are silent; once it returns True a read
    returns b"", as at the end of the input (a blocked read would never see it)."""
    if hasattr(source, "read"):
        return ByteSource(source, getattr(source, "name", "<stream>"), None, owned=False)
    path = os.fspath(source)
    if path == "-":
        if sys.stdin is None:
            raise SourceError("standard input is closed")
        # Read with read1 only, which never leaves bytes in its buffer that the descriptor's
        # poll could not see (bytes a caller read into it before are returned first).
        return _detect_gzip(sys.stdin.buffer, "<stdin>", None, owned=False, stop=stop)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise SourceError(f"no such file: {path}") from None
    except OSError as exc:
        raise SourceError(f"cannot open {path}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise SourceError(f"{path} is a directory, not a UBX log")
    regular = stat.S_ISREG(st.st_mode)
    try:
        f = open(path, "rb", buffering=-1 if regular else 0)
    except OSError as exc:
        raise SourceError(f"cannot open {path}: {exc.strerror}") from None
    return _detect_gzip(f, path, st.st_size if regular else None, owned=True, stop=stop)


class _Prefixed(io.RawIOBase):
    """Bytes already read from a stream, then the rest of it: a pipe cannot seek back."""

    def __init__(self, head: bytes, rest: BinaryIO, owned: bool, stop: Optional[Callable[[], bool]] = None) -> None:
        super().__init__()
        self._head, self._rest, self._owned, self._stop = head, rest, owned, stop

    def readable(self) -> bool:
        return True

    def put_back(self, head: bytes) -> None:
        """Bytes read through this object to be read again first."""
        self._head = head + self._head

    def close(self) -> None:
        if self._owned and not self.closed:
            self._rest.close()  # a FIFO opened by path (stdin stays open)
        super().close()

    def readinto(self, buf) -> int:
        if self._head:
            n = min(len(buf), len(self._head))
            buf[:n], self._head = self._head[:n], self._head[n:]
            return n
        if self._stop is not None and not self._wait():
            return 0  # stopped: the end of the input
        data = getattr(self._rest, "read1", self._rest.read)(len(buf))
        buf[: len(data)] = data
        return len(data)

    def _wait(self) -> bool:
        """Until the descriptor has bytes (or its end): True; False once stop() says so. stop()
        is asked only while the stream is silent."""
        try:
            fd = self._rest.fileno()
        except (OSError, AttributeError, ValueError, io.UnsupportedOperation):
            return True  # nothing to poll: read (and block) as before
        timeout = 0.0
        while True:
            try:
                if select.select([fd], [], [], timeout)[0]:
                    return True
            except (OSError, ValueError):  # not pollable (a Windows pipe)
                return True
            if self._stop():
                return False
            timeout = POLL_S


#: How often a silent pipe's reader asks its stop [s].
POLL_S = 0.2


def _detect_gzip(f: BinaryIO, name: str, size: Optional[int], owned: bool,
                 stop: Optional[Callable[[], bool]] = None) -> ByteSource:
    """Gzip by content (its magic bytes). Files are peeked; a pipe or FIFO may deliver one byte
    at a time, so its first two are read and put back in front of the rest."""
    try:
        if size is not None and isinstance(f, io.BufferedReader):
            head = f.peek(2)[:2]
        else:
            raw = _Prefixed(b"", f, owned, stop)  # the first bytes wait as politely as the rest
            head = b""
            while len(head) < 2 and (more := raw.read(2 - len(head))):
                head += more
            raw.put_back(head)
            f = io.BufferedReader(raw)
    except OSError as exc:
        raise SourceError(f"cannot read {name}: {exc.strerror or exc}") from None
    if head == _GZIP_MAGIC:
        return ByteSource(gzip.GzipFile(fileobj=f, mode="rb"), name, size, owned=owned)
    return ByteSource(f, name, size, owned=owned)
