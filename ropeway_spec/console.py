"""Capturing a solver's raw console output (C++ and Python prints alike)."""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def captured_stdout(enabled: bool = True) -> Iterator[list[str]]:
    """Redirect file descriptor 1 (C++ and Python prints alike) into a buffer.

    Yields a list that holds the captured text once the block has ended.
    With ``enabled=False`` nothing is redirected and the list stays empty.
    """
    captured: list[str] = []
    if not enabled:
        yield captured
        return
    sys.stdout.flush()
    saved = os.dup(1)
    python_level = io.StringIO()  # Exudyn prints through sys.stdout, which a host (pytest) may have replaced
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        try:
            with contextlib.redirect_stdout(python_level):
                yield captured
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            sink.seek(0)
            captured.append(sink.read().decode(errors="replace") + python_level.getvalue())
