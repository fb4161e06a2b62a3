"""Sweeps listen where they should: the default cluster on loopback only,
a tls:// scheduler with certificate files (dask Security)."""
import datetime
import os
import socket

import numpy as np
import psutil
import pytest

from meso_ddt.params import ParameterError
from meso_ddt.studies import connect, make_security, run_sweeps

SMALL = """
[solver]
N = 20
tol = 0.5
lo = 50.0
hi = 150.0
[[sweep]]
name = "a"
values.gamma = [6, 12]
"""


def _listening(pids):
    """{(pid, ip, port)} of the TCP sockets listening in processes ``pids``,
    read from the kernel's socket tables (psutil): nothing is sent anywhere."""
    out = set()
    for pid in pids:
        try:
            conns = psutil.Process(pid).net_connections(kind="inet")
        except psutil.NoSuchProcess:
            continue
        out |= {(pid, c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN}
    return out


def _cluster_pids(cluster):
    """This process (it runs the scheduler) and every process the cluster
    started (nannies, workers)."""
    me = psutil.Process(os.getpid())
    return [me.pid] + [c.pid for c in me.children(recursive=True)]


def test_default_cluster_listens_on_loopback_only():
    before = _listening([os.getpid()])
    client, cluster = connect(None, 2)
    try:
        addr = client.scheduler.address
        assert addr.startswith("tcp://127.0.0.1:")
        assert all(w.startswith("tcp://127.0.0.1:") for w in client.scheduler_info()["workers"])
        port = int(addr.rsplit(":", 1)[1])
        worker_pids = set(client.run(os.getpid).values())
        socks = _listening(_cluster_pids(cluster)) - before
        # the scheduler's port and every worker process hold a listening socket ...
        assert (os.getpid(), "127.0.0.1", port) in socks
        assert worker_pids <= {pid for pid, _, _ in socks}
        # ... and every listening socket of the cluster is bound to loopback
        # (none to 0.0.0.0, ::, or another address of the machine)
        assert all(ip == "127.0.0.1" for _, ip, _ in socks), sorted(socks)
        socket.create_connection(("127.0.0.1", port), timeout=2).close()
    finally:
        client.close()
        cluster.close()


def _write_certs(tmp_path):
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import rsa
    from cryptography.x509.oid import NameOID
    key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "meso-ddt-test")])
    now = datetime.datetime.now(datetime.timezone.utc)
    cert = (x509.CertificateBuilder().subject_name(name).issuer_name(name).public_key(key.public_key())
            .serial_number(x509.random_serial_number()).not_valid_before(now - datetime.timedelta(days=1))
            .not_valid_after(now + datetime.timedelta(days=1))
            .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
            .add_extension(x509.SubjectAlternativeName([x509.DNSName("localhost")]), critical=False)
            .sign(key, hashes.SHA256()))
    cert_file, key_file = tmp_path / "cert.pem", tmp_path / "key.pem"
    cert_file.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    key_file.write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                           serialization.NoEncryption()))
    return str(cert_file), str(key_file)


def test_sweep_through_a_tls_scheduler(tmp_path):
    from dask.distributed import LocalCluster, Security
    cert, key = _write_certs(tmp_path)
    sec = Security(tls_ca_file=cert, tls_client_cert=cert, tls_client_key=key,
                   tls_scheduler_cert=cert, tls_scheduler_key=key, tls_worker_cert=cert,
                   tls_worker_key=key, require_encryption=True)
    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tls://",
                      host="127.0.0.1", security=sec, dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        # a plain tcp:// client cannot talk to it
        with pytest.raises(ParameterError):
            run_sweeps(str(cfg), str(tmp_path / "x.nc"), scheduler=cluster.scheduler_address,
                       progress=False)
        tree = run_sweeps(str(cfg), str(tmp_path / "tls.nc"), scheduler=cluster.scheduler_address,
                          progress=False, security=make_security(cert, cert, key))
    thr = tree["a"].to_dataset()["u_p_threshold"].values
    assert np.all(np.isfinite(thr)) and thr[1] > thr[0]     # rises with gamma (Fig. 7a)


def test_tls_options_are_checked(tmp_path):
    with pytest.raises(ParameterError, match="no such file"):
        make_security(str(tmp_path / "ca.pem"), str(tmp_path / "c.pem"))
    with pytest.raises(ParameterError, match="tls:// address needs"):
        connect("tls://127.0.0.1:1", 1, None)
