"""Writing results without ever leaving a half-written file: one atomic-write helper for the package.

Every file the package writes goes through :func:`atomic_path`: the content
is written to a hidden temporary file beside the target
(``.<name>.<random>.partial<ext>``, same folder, so the rename cannot cross a
file system), which replaces the target only once it is complete.  A failure
removes the temporary file; the target then keeps its previous content.
"""
from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager

__all__ = ["atomic_path", "atomic_open", "write_json", "PARTIAL_MARK"]

#: Part of the name of every temporary file (``.metrics.json.k3j2.partial.json``).
PARTIAL_MARK = ".partial"


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same extension); renamed onto ``path`` if the block succeeds."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    base = os.path.basename(path)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{base}.", suffix=PARTIAL_MARK + os.path.splitext(base)[1])
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@contextmanager
def atomic_open(path, mode: str = "w", encoding: str | None = "utf-8"):
    """``open`` for writing whose file appears at ``path`` only once it is closed after success."""
    with atomic_path(path) as tmp:
        with open(tmp, mode, encoding=None if "b" in mode else encoding) as fh:
            yield fh


def write_json(data, path) -> None:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_open(path) as fh:
        json.dump(data, fh, indent=2)
        fh.write("\n")
