"""``python -m pcvg_fmu.cli ARGS`` for the tests, each call a process of its own started without an interpreter
start-up: :func:`run_cli` returns what ``subprocess.run([sys.executable, "-m", "pcvg_fmu.cli", *args],
capture_output=True, text=True, cwd=..., env=..., timeout=...)`` returns.

A server interpreter, started once per session, imports numpy, SciPy, fmpy and pcvg_fmu, then forks one child
per call.  The child is the command: it runs ``pcvg_fmu.cli`` as ``__main__`` (runpy, as ``-m`` does) in the
call's folder and environment, with its own stdin (/dev/null), stdout and stderr (files), and leaves as a
``python -m`` process does (``sys.exit`` of the command, an uncaught exception's traceback and exit 1, atexit
handlers, interpreter finalisation): its exit code, a traceback or a crash (a negative code: the signal) show as
they would in a new interpreter.  What a fork does not give is a new interpreter's start-up: a call whose
environment differs from the server's in a variable that start-up reads (``PYTHON*``, the C runtime's, the
math libraries' thread counts, the locale) runs in a new interpreter instead, and so does every call with
``PCVG_TEST_CLI_SUBPROCESS=1`` (the plain way, for comparison).  Tests of the start-up itself, of the exit of a
process that ran pythonfmu FMUs, and of signals sent to a running command keep their own ``subprocess`` calls.
"""
from __future__ import annotations

import atexit
import json
import locale
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

__all__ = ["run_cli"]

#: The server: the imports once, then one fork per request line; the child breaks out and runs the command.
_SERVER = r"""
import json, os, runpy, sys
import numpy, scipy.linalg, scipy.optimize, fmpy, fmpy.fmi2, fmpy.fmi3
import pcvg_fmu.cli, pcvg_fmu.fmi.master, pcvg_fmu.fmi.build, pcvg_fmu.io
del sys.modules["pcvg_fmu.cli"], pcvg_fmu.cli       # the command's module runs as __main__ only, as with -m
requests = os.fdopen(os.dup(0), "rb", buffering=0)
replies = os.fdopen(os.dup(1), "wb", buffering=0)
null = os.open(os.devnull, os.O_RDWR)
os.dup2(null, 0)
os.dup2(null, 1)
import gc
gc.freeze()             # the imports stay put in the children: their exit does not copy the server's pages
job, pending = None, b""
while job is None:
    chunk = requests.read(65536)
    if not chunk:
        sys.exit(0)
    pending += chunk
    while b"\n" in pending and job is None:
        line, pending = pending.split(b"\n", 1)
        req = json.loads(line)
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            job = req
            break
        replies.write(json.dumps({"pid": pid}).encode() + b"\n")
        _, status = os.waitpid(pid, 0)
        replies.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}).encode() + b"\n")
requests.close()
replies.close()
os.close(null)
os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
os.dup2(os.open(job["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), 1)
os.dup2(os.open(job["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), 2)
os.chdir(job["cwd"])
os.environ.clear()
os.environ.update(job["env"])
sys.argv = ["-m", *job["args"]]
del json, job, pending, req, requests, replies, null, pid, chunk, line
runpy.run_module("pcvg_fmu.cli", run_name="__main__", alter_sys=True)
"""

#: Environment variables an interpreter reads at start-up (or its libraries at import): a call that changes
#: one of them gets a new interpreter.
_STARTUP_PREFIXES = ("PYTHON", "LD_", "MALLOC", "OPENBLAS", "OMP_", "MKL_", "GOTO", "LC_", "LANG", "TZ", "MPL")


def _startup(env) -> dict:
    return {k: v for k, v in env.items() if k.startswith(_STARTUP_PREFIXES)}


def _text(data: bytes) -> str:
    """Bytes as ``subprocess.run(text=True)`` decodes them (the locale's encoding, universal newlines)."""
    return data.decode(locale.getpreferredencoding(False)).replace("\r\n", "\n").replace("\r", "\n")


class _Server:
    def __init__(self):
        self.env = dict(os.environ)
        self.folder = Path(tempfile.mkdtemp(prefix="pcvg-test-cli-"))
        self.proc = subprocess.Popen([sys.executable, "-c", _SERVER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=open(self.folder / "server.log", "wb"), env=self.env)
        self.pending = b""
        self.calls = 0

    def _reply(self, deadline):
        while b"\n" not in self.pending:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([self.proc.stdout], [], [], wait)
            if not ready:
                return None
            chunk = os.read(self.proc.stdout.fileno(), 65536)
            if not chunk:
                raise RuntimeError(f"the test CLI server died: {(self.folder / 'server.log').read_text()[-2000:]}")
            self.pending += chunk
        line, self.pending = self.pending.split(b"\n", 1)
        return json.loads(line)

    def run(self, args, cwd, env, timeout):
        self.calls += 1
        out, err = self.folder / f"{self.calls}.out", self.folder / f"{self.calls}.err"
        request = {"args": args, "cwd": str(cwd), "env": env, "stdout": str(out), "stderr": str(err)}
        self.proc.stdin.write(json.dumps(request).encode() + b"\n")
        self.proc.stdin.flush()
        pid = self._reply(None)["pid"]
        reply = self._reply(None if timeout is None else time.monotonic() + timeout)
        timed_out = reply is None
        if timed_out:
            os.kill(pid, signal.SIGKILL)
            reply = self._reply(None)
        stdout, stderr = _text(out.read_bytes()), _text(err.read_bytes())
        out.unlink()
        err.unlink()
        cmd = [sys.executable, "-m", "pcvg_fmu.cli", *args]
        if timed_out:
            raise subprocess.TimeoutExpired(cmd, timeout, stdout, stderr)
        return subprocess.CompletedProcess(cmd, reply["code"], stdout, stderr)

    def close(self):
        import shutil

        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
        shutil.rmtree(self.folder, ignore_errors=True)


_server: _Server | None = None
_lock = threading.Lock()


def _close():
    global _server
    if _server is not None:
        _server.close()
        _server = None


def _plain(args, cwd, env, timeout):
    return subprocess.run([sys.executable, "-m", "pcvg_fmu.cli", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=timeout)


def run_cli(args, *, cwd=None, env=None, timeout=None) -> subprocess.CompletedProcess:
    """``python -m pcvg_fmu.cli *args`` in ``cwd`` (default: this process's) with ``env`` (default: this
    process's environment), its output captured as text; :class:`subprocess.TimeoutExpired` after ``timeout``
    seconds (the command killed)."""
    global _server
    args = [str(a) for a in args]
    env = dict(os.environ if env is None else env)
    cwd = os.getcwd() if cwd is None else cwd
    plain = (os.environ.get("PCVG_TEST_CLI_SUBPROCESS") == "1" or not hasattr(os, "fork")
             or not _lock.acquire(blocking=False))
    if plain:
        return _plain(args, cwd, env, timeout)
    try:
        if _server is None or _server.proc.poll() is not None:
            if _startup(env) != _startup(dict(os.environ)):
                return _plain(args, cwd, env, timeout)
            if _server is None:
                atexit.register(_close)
            _server = _Server()
        elif _startup(env) != _startup(_server.env):
            return _plain(args, cwd, env, timeout)
        return _server.run(args, cwd, env, timeout)
    finally:
        _lock.release()
