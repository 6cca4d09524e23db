"""Parameter maps on real dask.distributed clusters (processes, loopback, TLS): determinism, faults, security.

The reference for every check is the same map computed serially in this process
(the ``serial`` fixture of conftest.py). One TLS cluster with certificates written to
files, as a user's cluster would have, serves the tests of a given ``--scheduler``.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import zarr

from herringbone.distributed.map import TLSFiles, open_map, run_map
from herringbone.errors import HerringboneError
from tests.distributed.conftest import CLI_ARGS, assert_same, spec


def done_count(path) -> int:
    """Finished blocks of a store being written (0 while it does not exist yet)."""
    if not path.exists():
        return 0
    return int(np.asarray(zarr.open_group(str(path / "_status"), mode="r")["done"][:]).sum())


def no_global_dask_state():
    """No distributed Client is the default and the dask configuration names no scheduler."""
    import dask
    from distributed.client import _get_global_client

    return _get_global_client() is None and dask.config.get("scheduler", None) is None


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory):
    """A LocalCluster with TLS whose CA, certificate and key are files, like a user's own cluster."""
    from distributed import LocalCluster, Security

    sec = Security.temporary()
    d = tmp_path_factory.mktemp("tls")
    files = {}
    for name, pem in (("ca.pem", sec.tls_ca_file), ("cert.pem", sec.tls_client_cert), ("key.pem", sec.tls_client_key)):
        (d / name).write_text(pem)
        files[name] = d / name
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", security=sec, silence_logs=logging.ERROR)
    try:
        yield cluster, TLSFiles(files["ca.pem"], files["cert.pem"], files["key.pem"])
    finally:
        cluster.close()


def test_local_cluster_uses_tls_on_loopback_and_is_bit_identical_to_serial(serial, tmp_path):
    res = run_map(spec(), tmp_path / "dask.zarr", n_workers=2)
    assert res.chunks_computed == 8 and res.repaired == ()
    assert res.scheduler.startswith("tls://127.0.0.1:") and res.dashboard.startswith("http://127.0.0.1:")
    assert_same(open_map(tmp_path / "dask.zarr"), serial)
    assert no_global_dask_state()  # the map's Client leaves nothing behind for later dask users (netCDF writes)
    for chunk in (1, 12):  # other chunkings (a point alone, blocks of two whole rows), serially
        run_map(spec(chunk=chunk), tmp_path / f"c{chunk}.zarr", scheduler="serial")
        assert_same(open_map(tmp_path / f"c{chunk}.zarr"), serial)


def test_tls_cluster_refuses_a_client_without_its_credentials(tls_cluster):
    from distributed import Client, Security

    cluster, _ = tls_cluster
    with pytest.raises((OSError, TimeoutError)):
        Client(cluster.scheduler_address, security=Security.temporary(), timeout=3, set_as_default=False)
    assert no_global_dask_state()


def test_killed_worker_map_still_completes_identically(serial, tls_cluster, tmp_path):
    from distributed import Client

    cluster, tls = tls_cluster
    path = tmp_path / "kill.zarr"
    sp = spec(chunk=2)  # 12 blocks, so that many are still pending when the worker dies
    with Client(cluster, security=cluster.security, set_as_default=False) as client:
        pids = list(client.run(os.getpid).values())
        outcome = {}

        def run():
            try:
                outcome["result"] = run_map(sp, path, scheduler=cluster.scheduler_address, tls=tls)
            except Exception as e:  # noqa: BLE001
                outcome["error"] = repr(e)

        t = threading.Thread(target=run)
        t.start()
        deadline = time.time() + 120
        while time.time() < deadline and done_count(path) == 0:  # the first finished block, then kill a worker
            time.sleep(0.02)
        done_at_kill = done_count(path)
        os.kill(pids[0], signal.SIGKILL)
        t.join(timeout=300)
    assert not t.is_alive() and "error" not in outcome, outcome
    assert 0 < done_at_kill < 12  # blocks were still pending when the worker died
    res = outcome["result"]
    assert res.chunks_computed == 12  # each block written once: nothing finished was recomputed
    assert res.scheduler == cluster.scheduler_address and res.scheduler.startswith("tls://")
    assert_same(open_map(path), serial)
    assert no_global_dask_state()


def test_tls_scheduler_without_certificates_or_wrong_scheme_is_refused(tls_cluster, tmp_path):
    cluster, tls = tls_cluster
    with pytest.raises(HerringboneError) as e:
        run_map(spec(), tmp_path / "m.zarr", scheduler=cluster.scheduler_address)
    assert "--tls-ca-file" in str(e.value)
    plain = cluster.scheduler_address.replace("tls://", "tcp://")
    with pytest.raises(HerringboneError) as e:
        run_map(spec(), tmp_path / "m.zarr", scheduler=plain, tls=tls)
    assert "need tls://" in str(e.value)
    assert not (tmp_path / "m.zarr").exists()


def _cli(path, *extra):
    return [sys.executable, "-m", "herringbone.cli", "map", "paper", *CLI_ARGS, "-o", str(path), *extra]


def test_killed_client_resumes_without_recomputing(serial, tmp_path):
    path = tmp_path / "resume.zarr"
    proc = subprocess.Popen(_cli(path, "--chunk", "2", "--scheduler", "serial"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 180
    # killed at the first finished block (a fresh clone's CI once saw the client finish all 12 blocks between
    # two looks when the test waited for 3, polling every 20 ms)
    while time.time() < deadline and proc.poll() is None and done_count(path) == 0:
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)  # kill -9 of the client, mid-run
    proc.wait()
    before = done_count(path)
    assert 0 < before < 12
    res = run_map(spec(chunk=2), path, scheduler="serial")
    assert res.chunks_computed == 12 - before and res.repaired == ()  # nothing finished is computed twice
    assert_same(open_map(path), serial)


def test_ctrl_c_exits_130_without_worker_tracebacks_and_leaves_a_consistent_store(serial, tmp_path):
    path = tmp_path / "int.zarr"
    # a terminal's Ctrl-C sends SIGINT to the whole foreground process group: the client and its workers
    proc = subprocess.Popen(_cli(path, "--chunk", "3", "--workers", "2"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=os.environ | {"COLUMNS": "200"})
    deadline = time.time() + 180
    while time.time() < deadline and proc.poll() is None and done_count(path) < 3:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert "interrupted" in stderr
    ds = open_map(path)  # verified: every finished block passes its checksums
    assert 3 <= ds.attrs["chunks_done"] < 8
    res = run_map(spec(), path, scheduler="serial")
    assert res.chunks_computed == 8 - ds.attrs["chunks_done"] and res.repaired == ()
    assert_same(open_map(path), serial)


def test_map_command_on_a_tls_scheduler_with_the_users_certificates(serial, tls_cluster, tmp_path):
    from typer.testing import CliRunner

    from herringbone.cli import app

    cluster, tls = tls_cluster
    r = CliRunner().invoke(app, ["map", "paper", *CLI_ARGS, "-o", str(tmp_path / "m.zarr"), "--chunk", "3",
                                 "--scheduler", cluster.scheduler_address, "--tls-ca-file", str(tls.ca_file),
                                 "--tls-cert", str(tls.cert), "--tls-key", str(tls.key)])
    assert r.exit_code == 0, r.output
    assert "8 chunks computed now, 8 of 8 done" in r.output
    assert_same(open_map(tmp_path / "m.zarr"), serial)
    assert no_global_dask_state()


def _worker_environ() -> dict:
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}


def test_local_workers_run_without_dasks_malloc_trim_threshold(monkeypatch):
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers by default (distributed.yaml,
    # nanny.pre-spawn-environ), which turns off glibc's dynamic mmap threshold (mallopt(3)); the
    # command's own cluster leaves it out and keeps Dask's one-thread BLAS settings. The dask
    # configuration is left as it was.
    import dask
    import distributed  # noqa: F401  (loads the distributed configuration)

    from herringbone.distributed.map import _dask_client

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    before = dask.config.get("distributed.nanny.pre-spawn-environ")
    assert before["MALLOC_TRIM_THRESHOLD_"] == 65536  # Dask's default, which the command removes
    with _dask_client(None, 1, None) as (client, threads):
        env = client.submit(_worker_environ, pure=False).result()
    assert env == {"MALLOC_TRIM_THRESHOLD_": None, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    assert threads == 1
    assert dask.config.get("distributed.nanny.pre-spawn-environ") == before
    assert no_global_dask_state()
