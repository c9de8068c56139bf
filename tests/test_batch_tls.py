"""#24 class 9: batch through a Dask scheduler over mutual TLS (certificates
made here with openssl: a throw-away CA and one certificate for 127.0.0.1)."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from flightopt.errors import FlightoptError
from flightopt.workflows import batch

pytestmark = pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl not installed")


def _certs(d):
    def ossl(*args):
        subprocess.run(["openssl", *args], cwd=d, check=True, capture_output=True)

    ossl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "1",
         "-subj", "/CN=flightopt test CA")
    ossl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr", "-subj", "/CN=localhost")
    (d / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    ossl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
         "node.pem", "-days", "1", "-extfile", "ext.cnf")
    return {"ca_file": str(d / "ca.pem"), "cert": str(d / "node.pem"), "key": str(d / "node.key")}


def test_batch_plans_through_a_tls_scheduler(tmp_path):
    from dask.distributed import LocalCluster
    from distributed.security import Security

    tls = _certs(tmp_path)
    sec = Security(tls_ca_file=tls["ca_file"], tls_scheduler_cert=tls["cert"], tls_scheduler_key=tls["key"],
                   tls_worker_cert=tls["cert"], tls_worker_key=tls["key"], tls_client_cert=tls["cert"],
                   tls_client_key=tls["key"], require_encryption=True)
    flights = tmp_path / "f.csv"
    flights.write_text("id,aircraft,origin,destination,departure_utc,mass_kg,fuel_kg,ci\n"
                       "T1,A320,EGLL,LEMD,2011-01-15T10:00:00Z,66000,9000,20\n")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tls://", host="127.0.0.1",
                      security=sec, dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://127.0.0.1:")
        with pytest.raises(FlightoptError, match="needs --tls-ca-file"):
            batch.run(str(flights), str(tmp_path / "o"), scheduler=addr, generations=5)
        s = batch.run(str(flights), str(tmp_path / "o"), scheduler=addr, tls=tls, generations=5)
        assert s["ok"] == 1
    rows = batch.load_results(str(tmp_path / "o"))
    assert rows[0]["status"] == "ok" and rows[0]["fuel_kg"] > 0


@pytest.mark.parametrize("scheduler, tls, words", [
    ("tcp://10.0.0.1:8786", {"ca_file": "x"}, "unencrypted address"),
    (None, {"cert": "x"}, "are for a --scheduler tls://"),
    ("tls://10.0.0.1:8786", {"ca_file": "/nonexistent/ca.pem", "cert": "a", "key": "b"}, "no such file"),
])
def test_tls_options_are_checked_before_any_work(scheduler, tls, words):
    with pytest.raises(FlightoptError, match=words):
        batch.security(scheduler, tls)
