"""Column blocks on a Dask LocalCluster: the same field as in-process, progress, Cancel,
and a worker killed mid-run (its blocks are redone elsewhere)."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
import pyvista as pv

import distributed  # the test extra installs it (hcvis[dask])

import hcvis
from hcvis import Cage


def icosphere(nsub: int = 1) -> Cage:
    s = pv.Icosphere(nsub=nsub)
    return Cage(s.points, s.regular_faces)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", memory_limit=0)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture
def small_blocks(monkeypatch):
    from hcvis import _memory

    monkeypatch.setattr(_memory, "MAX_BLOCK", 4)  # 42 columns: 11 blocks
    monkeypatch.setattr(_memory, "DIRECT_BLOCK", 4)


def test_a_dask_field_equals_the_in_process_one(client, small_blocks):
    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=4)
    stages = []
    remote = hcvis.harmonic_field(cage, level=4, client=client,
                                  progress=lambda f, s: stages.append(s))
    np.testing.assert_array_equal(remote.store.node_ids, local.store.node_ids)
    assert np.abs(remote.store.values.astype(float) - local.store.values).max() <= 1e-12
    assert sum("(Dask)" in s for s in stages) == 11
    assert any("on 2 workers" in s for s in stages)


def test_the_block_solver_workers_use_is_the_in_process_arithmetic():
    from hcvis._lattice import _rasterize, assemble
    from hcvis._solvers3d import BlockSolver, solve_spd_3d
    from hcvis.field import make_grid

    cage = icosphere(1)
    grid = make_grid(cage, 4)
    ras, _, _, dims = _rasterize(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    for method, dtype in (("amg", np.float32), ("amg", np.float64), ("auto", np.float64)):
        whole = solve_spd_3d(A, B, method=method, block=5,
                             out=np.empty((A.shape[0], B.shape[1]), dtype))
        solver = BlockSolver(A, method=method)
        for start in range(0, B.shape[1], 5):
            stop = min(B.shape[1], start + 5)
            np.testing.assert_array_equal(solver.solve(B, start, stop, dtype=dtype),
                                          whole[:, start:stop])


def test_cancel_stops_the_blocks_on_the_workers(client, small_blocks):
    cage = icosphere(1)

    def progress(fraction, stage):
        if "(Dask)" in stage:
            raise hcvis.Cancelled

    with pytest.raises(hcvis.Cancelled):
        hcvis.harmonic_field(cage, level=4, client=client, progress=progress)
    # queued blocks are dropped at once; a block already running finishes on its worker
    # (its result is discarded): soon nothing of ours is queued or running
    import time

    def ours():
        return [k for keys in client.processing().values() for k in keys
                if "hcvis-columns" in str(k)]

    deadline = time.monotonic() + 60
    while ours() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not ours()
    assert not [k for k in client.who_has() if "hcvis-columns" in str(k)]


def test_a_worker_killed_mid_run_has_its_blocks_redone(client, small_blocks):
    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=5)
    pids = client.run(os.getpid)
    killed = []

    def progress(fraction, stage):
        if "(Dask)" in stage and not killed:
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    remote = hcvis.harmonic_field(cage, level=5, client=client, progress=progress)
    assert killed
    assert np.abs(remote.store.values.astype(float) - local.store.values).max() <= 1e-12
    # the killed process is gone (its nanny may have started a new one)
    with pytest.raises(OSError):
        os.kill(killed[0], 0)


def test_compute_with_two_local_workers_writes_the_same_field(tmp_path):
    from hcvis.cli import main

    s = pv.Icosphere(nsub=1)
    s.save(tmp_path / "ball.vtp")
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                 "-o", str(tmp_path / "one.vtkhdf")]) == 0
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q", "--workers", "2",
                 "-o", str(tmp_path / "two.vtkhdf")]) == 0
    one = hcvis.HarmonicField.load(tmp_path / "one.vtkhdf")
    two = hcvis.HarmonicField.load(tmp_path / "two.vtkhdf")
    assert np.abs(one.store.values.astype(float) - two.store.values).max() <= 1e-12
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                 "--scheduler", "tcp://127.0.0.1:1", "-o", str(tmp_path / "x.vtkhdf")]) == 2
    assert not (tmp_path / "x.vtkhdf").exists()
