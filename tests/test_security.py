"""Sweeps listen where they should: the default cluster on loopback only,
a tls:// scheduler with certificate files (dask Security)."""
import datetime
import socket

import numpy as np
import pytest

from meso_ddt.params import ParameterError
from meso_ddt.studies import _connect, make_security, run_sweeps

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


def _non_loopback_ip():
    try:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.connect(("192.0.2.1", 9))          # no packet is sent for UDP connect
        ip = s.getsockname()[0]
        s.close()
        return None if ip.startswith("127.") else ip
    except OSError:
        return None


def test_default_cluster_listens_on_loopback_only():
    client, cluster = _connect(None, 1)
    try:
        addr = client.scheduler.address
        assert addr.startswith("tcp://127.0.0.1:")
        assert all(w.startswith("tcp://127.0.0.1:") for w in client.scheduler_info()["workers"])
        port = int(addr.rsplit(":", 1)[1])
        ip = _non_loopback_ip()
        if ip is not None:
            with pytest.raises(OSError):
                socket.create_connection((ip, port), timeout=2).close()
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
    pytest.importorskip("cryptography")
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
        _connect("tls://127.0.0.1:1", 1, None)
