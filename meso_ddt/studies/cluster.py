"""Where the work runs: a Dask client on a scheduler address (tcp:// or
tls://) or on a LocalCluster listening on 127.0.0.1 only."""
from __future__ import annotations

import contextlib
import logging
import os
import shlex
import signal

from ..spec import ParameterError

# the scheduler serves /health etc. over HTTP even with the dashboard off: keep
# it on 127.0.0.1 on a free port (not 8787, which another cluster may hold)
LOCAL_SCHEDULER_KWARGS = {"dashboard_address": "127.0.0.1:0"}
# one run at a time per worker process, single-threaded: set before Numba
# is imported in the worker (README, Transient studies); a LocalCluster has a process per core
WORKER_ENV = {"NUMBA_NUM_THREADS": "1"}


def single_thread() -> None:
    """On a worker of a cluster we did not start: run Numba's parallel
    kernels on one thread (the worker runs one task per core)."""
    import numba
    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)


def make_security(tls_ca=None, tls_cert=None, tls_key=None):
    """``dask.distributed.Security`` for a ``tls://`` scheduler from
    certificate files (PEM), or None when none are given. Missing files are
    reported at once, one line each."""
    files = {"tls_ca": tls_ca, "tls_cert": tls_cert, "tls_key": tls_key}
    if not any(files.values()):
        return None
    errors = [f"{k} = {v!r}: no such file" for k, v in files.items() if v and not os.path.isfile(v)]
    if not (tls_ca and tls_cert):
        errors.append("TLS needs at least --tls-ca and --tls-cert (and --tls-key unless the "
                      "certificate file holds the key)")
    if errors:
        raise ParameterError(errors)
    from dask.distributed import Security
    return Security(tls_ca_file=tls_ca, tls_client_cert=tls_cert, tls_client_key=tls_key,
                    require_encryption=True)


def connect(scheduler, n_workers, security=None):
    """A Client, plus the LocalCluster we started (None for an existing one).

    ``scheduler`` may be ``tcp://`` or ``tls://`` (with ``security``, see
    :func:`make_security`). The default LocalCluster listens on 127.0.0.1
    only."""
    if security is not None and not (scheduler or "").startswith("tls://"):
        raise ParameterError([f"scheduler = {scheduler!r}: TLS certificates need a tls:// address"])
    if (scheduler or "").startswith("tls://") and security is None:
        raise ParameterError([f"scheduler = {scheduler!r}: a tls:// address needs --tls-ca and --tls-cert"])
    if scheduler:
        from dask.distributed import Client
        try:
            client = Client(scheduler, timeout="10s", security=security)
        except Exception as e:  # noqa: BLE001
            raise ParameterError([f"scheduler = {scheduler!r}: cannot connect: "
                                  f"{' '.join(str(e).split())}"]) from None
        try:
            client.wait_for_workers(1, timeout=60)
        except Exception:  # noqa: BLE001
            client.close()
            raise ParameterError([f"scheduler = {scheduler!r} has no workers"]) from None
        return client, None
    n = n_workers or os.cpu_count() or 2
    cluster = client = None
    try:
        with workers_deaf_to_sigint():
            from dask.distributed import Client, LocalCluster
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None,
                                   scheduler_kwargs=LOCAL_SCHEDULER_KWARGS, env=WORKER_ENV,
                                   silence_logs=logging.ERROR)     # no warning per cancelled task on Ctrl-C
            client = Client(cluster)
    except BaseException:           # Ctrl-C while Dask starts: nothing left running
        for obj in (client, cluster):
            if obj is not None:
                _close(obj)
        raise
    return client, cluster


def _close(obj) -> None:
    try:
        obj.close()
    except Exception:  # noqa: BLE001 - shutting down after Ctrl-C
        pass


@contextlib.contextmanager
def workers_deaf_to_sigint():
    """Start Dask's worker processes deaf to SIGINT, and hold a Ctrl-C that
    comes meanwhile until the block ends (then KeyboardInterrupt).

    A terminal's Ctrl-C goes to the whole process group: the workers would
    each print a KeyboardInterrupt traceback. Here they are spawned
    through a small shell wrapper that ignores SIGINT before it starts the
    interpreter (an ignored signal stays ignored across ``exec``, and
    Python leaves it so), so only this process acts on Ctrl-C: it cancels
    the work, keeps what is done and closes the cluster. In a thread other
    than the main one (where signal handlers cannot be set) nothing is
    changed; where the temporary directory does not allow executables
    (a ``noexec`` mount) the workers are started as usual."""
    import multiprocessing.spawn as mp_spawn
    import sys
    import tempfile
    import threading
    if threading.current_thread() is not threading.main_thread() or os.name != "posix":
        yield
        return
    caught = []
    old_handler = signal.signal(signal.SIGINT, lambda *_: caught.append(1))
    old_exe = mp_spawn.get_executable()
    python = os.fsdecode(old_exe or sys.executable)
    with tempfile.TemporaryDirectory(prefix="meso_ddt-") as d:
        exe = deaf_python(d, python)
        if exe is not None:
            mp_spawn.set_executable(exe)
        try:
            yield
        except Exception:
            if caught:      # the Ctrl-C also reached a worker still starting (a Nanny failed): it is the cause
                raise KeyboardInterrupt("while the cluster started") from None
            raise
        finally:
            mp_spawn.set_executable(old_exe)
            signal.signal(signal.SIGINT, old_handler)
    if caught:
        raise KeyboardInterrupt("while the cluster started")


def deaf_python(directory: str, python: str) -> str | None:
    """Write ``directory/python``, a shell wrapper that starts ``python``
    with SIGINT ignored; its path, or None where the directory does not
    allow executables (a ``noexec`` mount)."""
    exe = os.path.join(directory, "python")
    with open(exe, "w") as f:
        f.write(f"#!/bin/sh\ntrap '' INT\nexec {shlex.quote(python)} \"$@\"\n")
    os.chmod(exe, 0o700)
    return exe if os.access(exe, os.X_OK) else None


def close_quietly(client, cluster):
    """Close a client and the cluster we started (either may be None),
    whatever state an interrupt left them in."""
    for obj in (client, cluster):
        if obj is None:
            continue
        try:
            obj.close()
        except Exception:  # noqa: BLE001 - shutting down after an error or Ctrl-C
            pass
