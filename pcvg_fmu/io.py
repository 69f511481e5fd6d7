"""Files in and out: atomic writes, whole result folders, and the checking of input files.

Writing.  Every file the package writes goes through :func:`atomic_path`: the
content is written to a hidden temporary file beside the target
(``.<name>.<random>.partial<ext>``, same folder, so the rename cannot cross a
file system), which replaces the target only once it is complete.  A failure
removes the temporary file; the target then keeps its previous content.  The
file gets the mode an ordinary ``open`` would give it (``0o666 & ~umask``).

A result set (the folder of ``pcvg demo`` / ``pcvg reproduce``) goes through
:func:`result_folder`: everything is written into a hidden sibling folder
``.<name>.partial-<pid>-<random>``, a ``manifest.json`` listing every file
(name, size, sha256), the command line and the time is added last, and only
then does the folder replace the target as a whole.  An interrupted run
leaves either the previous complete folder or no folder, plus at most hidden
``.<name>.partial-*`` / ``.<name>.old-*`` folders that the next successful
run removes.

Reading.  :class:`InputError` (a ``ValueError``) is raised for a missing or
corrupt input file, with a one-line message that starts with the file's path;
the CLI maps it to exit code 2.  :func:`check_fmu_file` checks an FMU file
before any FMI library touches it; :func:`load_json_file` reads a JSON input.
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
import zipfile
import zlib
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_open", "write_json", "PARTIAL_MARK", "InputError", "check_fmu_file",
           "load_json_file", "check_input_file", "check_writable_folder", "result_folder", "ResultFolder",
           "verify_result_folder", "check_result_target", "MANIFEST"]

#: Part of the name of every temporary file (``.metrics.json.k3j2.partial.json``).
PARTIAL_MARK = ".partial"
#: The file of a complete result set that lists the others.
MANIFEST = "manifest.json"


class InputError(ValueError):
    """A missing, unreadable or corrupt input file (or a bad input value): the message says which and what."""


# --------------------------------------------------------------------------- modes
def _umask() -> int:
    """The process umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _file_mode() -> int:
    return 0o666 & ~_umask()


def _dir_mode() -> int:
    return 0o777 & ~_umask()


# --------------------------------------------------------------------------- atomic files
@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same extension); renamed onto ``path`` if the block succeeds."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    base = os.path.basename(path)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{base}.", suffix=PARTIAL_MARK + os.path.splitext(base)[1])
    try:
        os.fchmod(fd, _file_mode())        # mkstemp makes 0600; a result file gets the umask's mode
    finally:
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


# --------------------------------------------------------------------------- input files
def _why(exc: BaseException) -> str:
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)


def check_input_file(path, what: str = "file") -> Path:
    """``path`` as a Path if it is a readable, non-empty regular file; otherwise :class:`InputError`."""
    p = Path(os.fspath(path))
    if not p.exists():
        raise InputError(f"{p}: no such {what}")
    if p.is_dir():
        raise InputError(f"{p}: is a folder, not a file")
    try:
        with open(p, "rb") as fh:
            empty = not fh.read(1)
    except OSError as exc:
        raise InputError(f"{p}: cannot read the {what}: {_why(exc)}") from None
    if empty:
        raise InputError(f"{p}: empty {what} (0 bytes)")
    return p


def load_json_file(path, what: str = "JSON file"):
    """The parsed content of a JSON file; :class:`InputError` naming the file, line and column if it is not JSON."""
    p = check_input_file(path, what)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a text file (invalid UTF-8 at byte {exc.start})") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read the {what}: {_why(exc)}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: malformed JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    except RecursionError:
        raise InputError(f"{p}: malformed JSON: nested too deeply") from None


def _platform() -> tuple[str, str]:
    try:
        from fmpy import platform, sharedLibraryExtension
        return platform, sharedLibraryExtension
    except ImportError:                       # pragma: no cover - fmpy is a dependency
        return "linux64", ".so"


_BINARY_MAGIC = {".so": b"\x7fELF", ".dll": b"MZ", ".dylib": None}


def _top_level_imports(tree) -> set[str]:
    """Absolute top-level imports of a module body (not those inside try blocks or functions)."""
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            names.update(alias.name.partition(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition(".")[0])
    return names


def parse_numbers(option: str, text: str, what: str = "numbers") -> list[float]:
    """``"0.1,-0.5;1"`` -> [0.1, -0.5, 1.0]; :class:`InputError` naming the option otherwise."""
    import math

    try:
        values = [float(x) for x in text.replace(";", ",").split(",") if x.strip()]
    except ValueError:
        raise InputError(f"{option} {text!r}: expected {what} separated by commas") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} {text!r}: expected finite {what} separated by commas")
    return values


def _installed(module: str) -> bool:
    """True if ``module`` can be imported from this Python's paths (not merely present in ``sys.modules``:
    a pythonfmu FMU run in this process leaves its bundled package imported after its folder is gone)."""
    import importlib.machinery
    import sys

    import os

    if module in sys.builtin_module_names:
        return True
    # pythonfmu puts each instantiated FMU's resources/ folder on sys.path: those are other FMUs, not installs
    paths = [p for p in sys.path if not (os.path.basename(os.path.normpath(p or ".")) == "resources" and
                                         os.path.isfile(os.path.join(os.path.dirname(os.path.normpath(p)),
                                                                     "modelDescription.xml")))]
    try:
        return importlib.machinery.PathFinder.find_spec(module, paths) is not None or \
            importlib.machinery.FrozenImporter.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def check_fmu_file(path) -> dict:
    """Check that ``path`` is an FMI 2.0 co-simulation FMU this machine can run; return what it found.

    Checked, in order: the file exists and is not empty; it is a zip archive
    whose members are intact (CRC); it holds ``modelDescription.xml``, which
    parses as XML and is an FMI 2.0 model description with a
    ``<CoSimulation modelIdentifier=...>``; the archive holds the binary for
    this platform (``binaries/linux64/<modelIdentifier>.so``), which looks like
    one; and for a pythonfmu FMU, ``resources/slavemodule.txt`` names a module
    present in ``resources/`` that parses and whose absolute imports are
    bundled or installed.  Any failure raises :class:`InputError` with one line
    naming the file and the problem.

    Returns ``{"model_identifier", "guid", "fmi_version", "generation_tool", "pythonfmu"}``.
    """
    import xml.etree.ElementTree as ET

    p = check_input_file(path, "FMU file")

    def bad(msg):
        return InputError(f"{p}: {msg}")

    try:
        with open(p, "rb") as fh:
            head = fh.read(4)
        zf = zipfile.ZipFile(p)
    except zipfile.BadZipFile:
        if head == b"PK\x03\x04":
            raise bad("truncated or damaged zip archive (no central directory): not a usable FMU") from None
        raise bad("not a zip archive, so not an FMU") from None
    except OSError as exc:
        raise bad(f"cannot read the FMU file: {_why(exc)}") from None
    with zf:
        try:
            broken = zf.testzip()
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError) as exc:
            raise bad(f"damaged zip archive ({exc})") from None
        if broken is not None:
            raise bad(f"damaged zip archive: member {broken} fails its CRC check")
        names = set(zf.namelist())
        md_name = "modelDescription.xml"
        if md_name not in names:
            raise bad(f"no {md_name} in the archive: not an FMU")
        try:
            root = ET.fromstring(zf.read(md_name))
        except ET.ParseError as exc:
            raise bad(f"{md_name}: malformed XML: {exc}") from None
        if root.tag != "fmiModelDescription":
            raise bad(f"{md_name}: root element <{root.tag}>, expected <fmiModelDescription>")
        version = root.get("fmiVersion")
        if version != "2.0":
            raise bad(f"{md_name}: fmiVersion {version!r}: only FMI 2.0 FMUs are supported")
        guid = root.get("guid")
        if not guid:
            raise bad(f"{md_name}: no guid attribute")
        cs = root.find("CoSimulation")
        if cs is None:
            raise bad(f"{md_name}: no <CoSimulation> element: not a co-simulation FMU")
        mid = cs.get("modelIdentifier")
        if not mid:
            raise bad(f"{md_name}: <CoSimulation> has no modelIdentifier")
        if root.find("ModelVariables") is None:
            raise bad(f"{md_name}: no <ModelVariables> element")

        platform, ext = _platform()
        binary = f"binaries/{platform}/{mid}{ext}"
        if binary not in names:
            present = sorted(n for n in names if n.startswith("binaries/") and not n.endswith("/"))
            raise bad(f"no binary for this platform ({binary}); the archive has "
                      f"{', '.join(present) if present else 'no binaries'}")
        magic = _BINARY_MAGIC.get(ext)
        if magic is not None:
            with zf.open(binary) as fh:
                if fh.read(len(magic)) != magic:
                    raise bad(f"{binary} is not a {platform} shared library")

        tool = root.get("generationTool") or ""
        pythonfmu = tool.lower().startswith("pythonfmu") or "resources/slavemodule.txt" in names
        if pythonfmu:
            if "resources/slavemodule.txt" not in names:
                raise bad("pythonfmu FMU without resources/slavemodule.txt: its Python resources are missing")
            module = zf.read("resources/slavemodule.txt").decode("utf-8", "replace").strip()
            source = f"resources/{module}.py"
            if not module or source not in names:
                raise bad(f"resources/slavemodule.txt names the module {module!r}, but {source} is missing: "
                          "its Python resources are incomplete")
            try:
                tree = ast.parse(zf.read(source), filename=source)
            except (SyntaxError, ValueError) as exc:
                raise bad(f"{source}: not valid Python ({exc})") from None
            for top in sorted(_top_level_imports(tree)):
                bundled = f"resources/{top}.py" in names or any(n.startswith(f"resources/{top}/") for n in names)
                if not bundled and not _installed(top):
                    raise bad(f"{source} imports {top!r}, which is neither bundled in resources/ nor installed: "
                              "its Python resources are incomplete")
    return {"model_identifier": mid, "guid": guid, "fmi_version": version, "generation_tool": tool,
            "pythonfmu": pythonfmu}


# --------------------------------------------------------------------------- result folders
def check_writable_folder(folder, what: str = "output folder") -> Path:
    """Create ``folder`` if needed and prove a file can be created in it; :class:`InputError` otherwise."""
    folder = Path(os.fspath(folder) or ".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InputError(f"{folder}: cannot be the {what}: a file of that name exists") from None
    except OSError as exc:
        raise InputError(f"{folder}: cannot create the {what}: {_why(exc)}") from None
    if not folder.is_dir():
        raise InputError(f"{folder}: cannot be the {what}: not a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pcvg-write-test-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{folder}: the {what} is not writable: {_why(exc)}") from None
    return folder


#: Files a result set of this package may hold (an older folder without a manifest may be replaced if it
#: holds only these).
_RESULT_FILES = re.compile(r"^(timeseries_[\w.-]*\.csv|metrics\.json|fig\d+[\w.-]*\.png|table\.txt|table4\.md|"
                           r"report\.html|anim_[\w.-]*\.gif|manifest\.json|\..*\.partial.*)$")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def _check_replaceable(t: Path) -> None:
    """The folder a run may replace must be a result set (or empty), never a folder of the user's."""
    cwd = Path.cwd().resolve()
    if not t.exists():
        return
    if not t.is_dir():
        raise InputError(f"{t}: cannot be the output folder: a file of that name exists")
    if cwd == t.resolve() or t.resolve() in cwd.parents:
        raise InputError(f"{t}: the output folder holds the current folder; choose another --out")
    listed = set()
    try:
        manifest = json.loads((t / MANIFEST).read_text(encoding="utf-8"))
        listed = {f["name"] for f in manifest.get("files", [])}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        pass
    try:
        entries = list(t.iterdir())
    except OSError as exc:
        raise InputError(f"{t}: cannot list the output folder: {_why(exc)}") from None
    foreign = sorted(e.name for e in entries
                     if e.name not in listed and not (e.is_file() and _RESULT_FILES.match(e.name))
                     and not (e.is_dir() and e.name.startswith(".") and PARTIAL_MARK in e.name))
    if foreign:
        shown = ", ".join(foreign[:4]) + (", ..." if len(foreign) > 4 else "")
        raise InputError(f"{t}: the output folder holds files that are not part of a pcvg result set "
                         f"({shown}); it would be replaced as a whole: choose another --out or empty it")


def check_result_target(target) -> Path:
    """Check, before any work, that a result set can be written to ``target``; :class:`InputError` if not.

    Its parent must be (made) writable, and an existing ``target`` must be a
    result set of this package (listed in its manifest, or only result files)
    or empty, since it will be replaced as a whole.
    """
    t = Path(os.path.realpath(os.fspath(target)))       # a symbolic link: the folder it points to is replaced
    if not t.name or t.name in (".", ".."):
        raise InputError(f"{target}: not a usable name for a result folder")
    _check_replaceable(t)
    check_writable_folder(t.parent, "parent of the output folder")
    return t


class ResultFolder:
    """A result set under construction: write into :attr:`path`; :meth:`commit` puts it at :attr:`target`.

    Made by :func:`result_folder`, which also removes the partial folder on failure.
    """

    def __init__(self, target, command=None):
        self.target = Path(os.path.realpath(os.fspath(target)))
        self.command = list(sys.argv if command is None else command)
        self.parent = self.target.parent
        self.name = self.target.name
        check_result_target(self.target)
        self.path = Path(tempfile.mkdtemp(dir=self.parent, prefix=f".{self.name}.partial-{os.getpid()}-"))
        self.committed = False

    def final(self, paths) -> list[Path]:
        """``paths`` (inside :attr:`path`) as they will be once committed (inside :attr:`target`), and the manifest."""
        return [self.target / Path(p).relative_to(self.path) for p in paths] + [self.target / MANIFEST]

    def _write_manifest(self):
        files = []
        for f in sorted(self.path.rglob("*")):
            if f.is_file() and f.name != MANIFEST:
                rel = f.relative_to(self.path).as_posix()
                files.append({"name": rel, "size": f.stat().st_size, "sha256": _sha256(f)})
        from . import __version__

        manifest = {"complete": True, "command": self.command, "cwd": os.getcwd(),
                    "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                    "pcvg_fmu_version": __version__, "files": files}
        write_json(manifest, self.path / MANIFEST)

    def commit(self) -> Path:
        """Add the manifest and put the folder at :attr:`target`, replacing an older one as a whole."""
        _check_replaceable(self.target)
        self._write_manifest()
        os.chmod(self.path, _dir_mode())
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(dir=self.parent, prefix=f".{self.name}.old-{os.getpid()}-"))
            os.replace(self.target, old)          # onto the empty placeholder: the old set moves aside whole
        try:
            os.replace(self.path, self.target)
        except BaseException:
            if old is not None and not self.target.exists():
                os.replace(old, self.target)
            raise
        self.committed = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        self.remove_stale()
        return self.target

    def discard(self):
        shutil.rmtree(self.path, ignore_errors=True)

    def remove_stale(self):
        """Remove ``.<name>.partial-<pid>-*`` / ``.<name>.old-<pid>-*`` left by runs that no longer run."""
        pattern = re.compile(rf"^\.{re.escape(self.name)}\.(partial|old)-(\d+)-")
        for entry in self.parent.iterdir():
            m = pattern.match(entry.name)
            if m and entry != self.path and entry.is_dir() and not _pid_alive(int(m.group(2))):
                shutil.rmtree(entry, ignore_errors=True)


@contextmanager
def result_folder(target, command=None):
    """Write a result set into a hidden folder, committed to ``target`` (with its manifest) only on success.

    Entering checks the target may be replaced and that its parent is
    writable (:class:`InputError` otherwise), so call it before the work.
    """
    rf = ResultFolder(target, command)
    try:
        yield rf
        rf.commit()
    except BaseException:
        if not rf.committed:
            rf.discard()
        raise


def verify_result_folder(folder) -> list[str]:
    """Problems of a result folder against its manifest: [] for a complete, intact set."""
    folder = Path(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        return [f"{folder / MANIFEST}: {exc}"]
    problems = []
    for f in manifest.get("files", []):
        p = folder / f["name"]
        if not p.is_file():
            problems.append(f"{p}: missing")
        elif p.stat().st_size != f["size"]:
            problems.append(f"{p}: {p.stat().st_size} bytes, the manifest says {f['size']}")
        elif _sha256(p) != f["sha256"]:
            problems.append(f"{p}: sha256 differs from the manifest")
    listed = {f["name"] for f in manifest.get("files", [])} | {MANIFEST}
    for p in folder.rglob("*"):
        if p.is_file() and p.relative_to(folder).as_posix() not in listed:
            problems.append(f"{p}: not in the manifest")
    return problems
