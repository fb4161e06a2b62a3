"""I/O failures reported as what they are (see docs/reliability.md).

A write that fails (a full disk, a permission, a quota) is not a solver
failure: :class:`WriteFailure` carries the OS error (``errno``), the path,
the simulated time reached and what is kept on disk, and prints as one
line, ``no space left on device writing FULL/r.nc at t = 31.4 us; ...``.
netCDF-C and HDF5 report most failed writes as ``RuntimeError("NetCDF: HDF
error")`` without the OS error: :func:`errno_of` recovers it from the
exception where netCDF4 carries it, else from the state of the file system
(free space, permissions) at the moment of the failure.

:func:`probe` is the up-front check of every command: it writes a real
block (:data:`PROBE_BYTES`) beside the output and removes it, so a full
disk or an unwritable place is refused before any work.
"""
from __future__ import annotations

import errno
import os
import shlex
import shutil

PROBE_BYTES = 1 << 20        # bytes written by the up-front check (a real block, not an empty file)
LOW_SPACE_BYTES = 1 << 20    # free space (bytes) below which a failed write is taken as a full disk
# exceptions a write through netCDF4/HDF5 raises when the OS refuses it
WRITE_ERRORS = (OSError, RuntimeError)


class WriteFailure(OSError):
    """A write that failed (exit 1): ``errno`` the OS error, ``filename`` the
    path, ``t`` the simulated time reached (s, or None), ``kept`` what the
    files on disk still hold (text), ``restart`` the restart file to resume
    from (or None: a rerun of the same command resumes)."""

    def __init__(self, err: int, path: str, t=None, kept: str = "", restart=None, detail: str = ""):
        super().__init__(err, reason(err), path)
        self.t, self.kept, self.restart, self.detail = t, kept, restart, detail

    def headline(self) -> str:
        """``REASON writing PATH [at t = T us]`` (the first clause of the line)."""
        at = "" if self.t is None else f" at t = {self.t * 1e6:.4g} us"
        detail = f" ({self.detail})" if self.detail and self.errno == errno.EIO else ""
        return f"{self.strerror} writing {self.filename}{at}{detail}"

    def __str__(self) -> str:
        return self.headline() + (f"; {self.kept}" if self.kept else "")


def reason(err: int) -> str:
    """The OS's text for ``err``, lower case (``no space left on device``)."""
    text = os.strerror(err) if err else "write failed"
    return text[:1].lower() + text[1:]


def _directory(path: str) -> str:
    return os.path.dirname(os.path.abspath(path)) or "."


def errno_of(exc: BaseException, path: str, need: int = 0) -> int:
    """The OS error behind a failed write of ``path``: the errno the
    exception carries (netCDF4 raises OSError with it where netCDF-C has
    one), else ENOSPC if the file system holds less free space than
    :data:`LOW_SPACE_BYTES` or ``need`` (bytes, what the write wanted to
    add), EACCES if the directory is not writable, else EIO."""
    seen = exc
    while seen is not None:             # the exception, or the OS error it was raised from
        e = getattr(seen, "errno", None)
        if isinstance(e, int) and e > 0:
            return e
        seen = seen.__cause__ or seen.__context__
    d = _directory(path)
    try:
        if shutil.disk_usage(d).free < max(LOW_SPACE_BYTES, need):
            return errno.ENOSPC
    except OSError:
        pass
    if not os.access(d, os.W_OK):
        return errno.EACCES
    return errno.EIO


def is_library_write_error(exc: BaseException) -> bool:
    """Whether ``exc`` is netCDF-C's or HDF5's report of a failed I/O
    operation (``RuntimeError("NetCDF: HDF error")`` and the like), not a
    solver's."""
    return isinstance(exc, RuntimeError) and str(exc).lstrip().startswith(("NetCDF:", "HDF"))


def failure(exc: BaseException, path: str, t=None, kept: str = "", restart=None, need: int = 0) -> WriteFailure:
    """A :class:`WriteFailure` for ``exc`` raised while writing ``path``
    (``t``: simulated time, s; ``need``: bytes the write wanted to add)."""
    if isinstance(exc, WriteFailure):
        return exc
    return WriteFailure(errno_of(exc, path, need), str(path), t, kept, restart, " ".join(str(exc).split()))


def probe(path: str, n_bytes: int = PROBE_BYTES) -> str | None:
    """Write ``n_bytes`` (synced) to a temporary file beside ``path`` and
    remove it: None if that worked, else the one-line reason (``no space
    left on device writing PATH``). Nothing is left behind."""
    tmp = os.path.join(_directory(path), f".{os.path.basename(path)}.probe{os.getpid()}")
    block = b"\0" * 65536
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as e:
        if e.errno == errno.ENOENT and os.path.isdir(_directory(path)):
            return f"{reason(e.errno)} writing {path} (directory {_directory(path)} takes no new files)"
        return f"{reason(e.errno)} writing {path}"
    try:
        left = n_bytes
        while left > 0:
            left -= _write_block(fd, block[:min(left, len(block))])
        os.fsync(fd)
    except OSError as e:
        return f"{reason(e.errno)} writing {path}"
    finally:
        os.close(fd)
        try:
            os.remove(tmp)
        except OSError:
            pass
    return None


def _write_block(fd: int, data: bytes) -> int:
    """``os.write`` (the probe's one write call; tests make it fail)."""
    return os.write(fd, data)


def resume_command(argv, restart=None) -> str:
    """The command line that resumes ``argv`` (the arguments after
    ``meso-ddt``): the same command, with ``--restart RESTART`` (replacing
    any earlier one) when a restart file is named."""
    args = [str(a) for a in argv]
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if restart is not None and a == "--restart":
            skip = True
            continue
        if restart is not None and a.startswith("--restart="):
            continue
        out.append(a)
    if restart is not None:
        out += ["--restart", str(restart)]
    return "meso-ddt " + shlex.join(out)


def failure_line(e: WriteFailure, argv) -> str:
    """What the command line prints for a failed write: one line, ending
    with the command that resumes once the cause is fixed."""
    cmd = resume_command(argv, e.restart) if argv is not None else None
    return str(e) + (f"; to go on, free space (or fix the cause) and run: {cmd}" if cmd else "")


def interrupted_line(e: KeyboardInterrupt, argv) -> str:
    """What the command line prints on Ctrl-C: one line, with the command
    that resumes where ``e`` is an :class:`Interrupted` that has one."""
    text = " ".join(str(e).split())
    cmd = resume_command(argv, getattr(e, "restart", None)) \
        if argv is not None and getattr(e, "resumable", False) else None
    return "interrupted" + (f": {text}" if text else "") + (f"; to go on, run: {cmd}" if cmd else "")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) with what was kept: ``restart`` the restart file
    to resume from (None: the same command resumes), ``resumable`` whether
    a resume command applies."""

    def __init__(self, text: str, restart=None, resumable: bool = True):
        super().__init__(text)
        self.restart, self.resumable = restart, resumable
