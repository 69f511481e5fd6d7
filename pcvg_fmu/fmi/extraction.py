"""Where the master's FMUs live on disk, and for how long: extraction folders and their removal.

Each FMU is extracted into its own temporary folder (``pcvg_<name>_*``, in ``$PCVG_EXTRACT_DIR`` if set,
:func:`extraction_root`), only this platform's binaries (:func:`_this_platform_only`).  A folder is released
(:func:`_release_folder`) once its instance is freed: the ``sys.path`` entry pythonfmu's binary added for it
goes, and a few background threads remove the folder (:class:`_Remover`: ``rmdir`` can wait milliseconds).  A
folder that Python modules were imported from stays until the interpreter exits (pythonfmu keeps the first
import of an FMU's bundled packages for the whole process); an ``atexit`` hook removes what is left.
:func:`extracted_folders` lists what this process still holds.  :mod:`pcvg_fmu.fmi.master` only steps.
"""
from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile

__all__ = ["EXTRACT_DIR_ENV", "extraction_root", "extracted_folders"]

#: Environment variable naming the folder FMUs are extracted into (default: the temporary folder).
EXTRACT_DIR_ENV = "PCVG_EXTRACT_DIR"


def extraction_root() -> str:
    """The folder the ``pcvg_<name>_*`` extractions go into: ``$PCVG_EXTRACT_DIR`` or the temporary folder."""
    root = os.environ.get(EXTRACT_DIR_ENV)
    if not root:
        return tempfile.gettempdir()
    root = os.path.abspath(root)
    os.makedirs(root, exist_ok=True)
    return root


#: Extracted folders still on disk: in use by an instance, or kept because modules were imported from them.
_EXTRACTED: set[str] = set()


class _Remover:
    """Removes released folders in a few background threads, with a bounded backlog.

    On some file systems each ``rmdir`` waits several milliseconds (ext4 with
    ``discard``: 3 ms here), which made a synchronous removal cost twice the
    instantiation itself; concurrent removals overlap those waits.  At most
    ``BACKLOG`` folders wait for removal: :meth:`remove` blocks beyond that.
    """

    WORKERS = 4
    BACKLOG = 16

    def __init__(self):
        self._pool = None
        self._pending: list = []

    @staticmethod
    def _rmtree(folder: str) -> None:
        shutil.rmtree(folder, ignore_errors=True)
        _EXTRACTED.discard(folder)

    def remove(self, folder: str) -> None:
        from concurrent.futures import ThreadPoolExecutor

        self._pending = [f for f in self._pending if not f.done()]
        try:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(self.WORKERS, thread_name_prefix="pcvg-rmtree")
            self._pending.append(self._pool.submit(self._rmtree, folder))
        except RuntimeError:                      # interpreter shutting down: no new threads
            self._rmtree(folder)
        while len(self._pending) > self.BACKLOG:
            self._pending.pop(0).result()

    def wait(self) -> None:
        """Wait until every folder handed over is removed."""
        while self._pending:
            self._pending.pop(0).result()


_REMOVER = _Remover()


_PID = os.getpid()
@atexit.register
def _remove_extracted() -> None:
    if os.getpid() != _PID:           # a forked child leaving: the folders are its parent's
        return
    _REMOVER.wait()
    for d in list(_EXTRACTED):
        shutil.rmtree(d, ignore_errors=True)
        _EXTRACTED.discard(d)


def extracted_folders(wait: bool = True) -> list[str]:
    """The extracted FMU folders this process still holds: in use, kept for imported modules, or
    (``wait=False``) still being removed."""
    if wait:
        _REMOVER.wait()
    return sorted(d for d in list(_EXTRACTED) if os.path.isdir(d))


def _under(path, roots) -> bool:
    return isinstance(path, str) and any(path == r or path.startswith(r + os.sep) for r in roots)


def _roots(folder: str) -> tuple:
    real = os.path.realpath(folder)
    return (folder,) if real == folder else (folder, real)


def _modules_imported_from(folder: str) -> list[str]:
    """Names of the modules in ``sys.modules`` whose files lie in ``folder``."""
    roots = _roots(folder)
    found = []
    for name, module in list(sys.modules.items()):
        try:
            where = getattr(module, "__file__", None)
            if where is None:                       # a namespace package: its __path__ entries
                where = next(iter(getattr(module, "__path__", None) or ()), None)
        except Exception:                           # a module with odd attributes: not one of an FMU
            continue
        if _under(where, roots):
            found.append(name)
    return found


def _release_folder(folder: str) -> bool:
    """Remove an extracted FMU folder once its instance is freed; True if removed.

    pythonfmu's binary put ``<folder>/resources`` on ``sys.path`` at
    instantiation; that entry goes too.  A folder modules were imported from is
    kept (see the module docstring) and removed at exit.
    """
    if _modules_imported_from(folder):
        return False
    roots = _roots(folder)
    sys.path[:] = [p for p in sys.path if not _under(p, roots)]
    for key in [k for k in sys.path_importer_cache if _under(k, roots)]:
        del sys.path_importer_cache[key]
    _REMOVER.remove(folder)
    return True


def _this_platform_only(member: str) -> bool:
    """Extract everything but other platforms' binaries."""
    from fmpy import platform

    return not member.startswith("binaries/") or member.startswith(f"binaries/{platform}/")
