"""Column blocks on a Dask LocalCluster: the same field as in-process, progress, Cancel,
and a worker killed mid-run (its blocks are redone elsewhere)."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
import pyvista as pv

import dask
import distributed  # the test extra installs it (hcvis[dask])

import hcvis
from hcvis import Cage


def icosphere(nsub: int = 1) -> Cage:
    s = pv.Icosphere(nsub=nsub)
    return Cage(s.points, s.regular_faces)


def _unknowns(cage: Cage, level: int) -> int:
    from hcvis._engine.lattice import rasterize_cage, assemble
    from hcvis.grid import make_grid

    ras, _, _, dims = rasterize_cage(cage, make_grid(cage, level))
    return assemble(cage, ras, dims)[1].shape[0]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", memory_limit=0)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture
def small_blocks(monkeypatch):
    from hcvis._engine import memory as _memory

    monkeypatch.setattr(_memory, "MAX_BLOCK", 4)  # 42 columns: 11 blocks
    monkeypatch.setattr(_memory, "DIRECT_BLOCK", 4)


def test_a_dask_field_equals_the_in_process_one(client, small_blocks):
    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=4)
    stages = []
    remote = hcvis.harmonic_field(cage, level=4, client=client,
                                  progress=lambda f, s: stages.append(s))
    np.testing.assert_array_equal(remote.store.node_ids, local.store.node_ids)
    # bit for bit, as the docs claim (the workers run the in-process arithmetic)
    np.testing.assert_array_equal(remote.store.values, local.store.values)
    assert sum("(Dask)" in s for s in stages) == 11
    assert any("on 2 workers" in s for s in stages)


def test_the_block_solver_workers_use_is_the_in_process_arithmetic():
    from hcvis._engine.lattice import rasterize_cage, assemble
    from hcvis._engine.solvers3d import BlockSolver, solve_spd_3d
    from hcvis.field import make_grid

    cage = icosphere(1)
    grid = make_grid(cage, 4)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    for method, dtype in (("amg", np.float32), ("amg", np.float64), ("auto", np.float64)):
        whole = solve_spd_3d(A, B, method=method, block=5,
                             out=np.empty((A.shape[0], B.shape[1]), dtype))
        solver = BlockSolver(A, method=method)
        for start in range(0, B.shape[1], 5):
            stop = min(B.shape[1], start + 5)
            np.testing.assert_array_equal(solver.solve(B, start, stop, dtype=dtype),
                                          whole[:, start:stop])


def _ours_on_the_scheduler(client) -> list[str]:
    """Keys of hcvis blocks the scheduler still knows (queued, processing or in memory)."""
    return client.run_on_scheduler(
        lambda dask_scheduler: [str(k) for k in dask_scheduler.tasks if "hcvis-columns" in str(k)])


def _wait_for_idle_workers(client, timeout: float = 120) -> None:
    """Until no worker executes a task (a cancelled running block finishes on its worker)."""
    import time

    deadline = time.monotonic() + timeout
    while any(client.run(lambda dask_worker: len(dask_worker.state.executing)).values()):
        assert time.monotonic() < deadline, "a worker is still executing"
        time.sleep(0.05)


@pytest.mark.parametrize("through", ["return", "zarr"])
def test_cancel_stops_the_blocks_on_the_workers(client, small_blocks, through, tmp_path):
    cage = icosphere(1)

    def progress(fraction, stage):
        if "(Dask)" in stage:
            raise hcvis.Cancelled

    threshold = 0 if through == "zarr" else None
    with dask.config.set({"hcvis.zarr-threshold": threshold, "hcvis.zarr-directory": str(tmp_path)}):
        with pytest.raises(hcvis.Cancelled):
            hcvis.harmonic_field(cage, level=4, client=client, progress=progress)
    # when Cancelled reaches the caller the scheduler has dropped every block (Dask's
    # cancel is a message sent without waiting: hcvis waits for it to take effect):
    # queued ones never run, finished ones are not kept
    assert _ours_on_the_scheduler(client) == []
    # a block that was running finishes on its worker and is discarded; a zarr block's
    # worker finds the store gone and removes what it wrote
    _wait_for_idle_workers(client)
    assert not [k for k in client.who_has() if "hcvis-columns" in str(k)]
    assert not client.run(lambda dask_worker: [str(k) for k in dask_worker.data
                                               if "hcvis-columns" in str(k)]).get(0, [])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("through", ["return", "zarr"])
def test_a_worker_killed_mid_run_has_its_blocks_redone(client, small_blocks, through, tmp_path):
    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=5)
    client.wait_for_workers(2, timeout=120)
    pids = client.run(os.getpid)
    killed = []
    stages = []

    def progress(fraction, stage):
        stages.append(stage)
        if "(Dask)" in stage and not killed:
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    threshold = 0 if through == "zarr" else None
    with dask.config.set({"hcvis.zarr-threshold": threshold, "hcvis.zarr-directory": str(tmp_path)}):
        remote = hcvis.harmonic_field(cage, level=5, client=client, progress=progress)
    assert killed
    assert any(("11 through zarr" in s) == (through == "zarr") for s in stages if "blocks on" in s)
    np.testing.assert_array_equal(remote.store.values, local.store.values)
    # the killed process is gone (its nanny starts a new one)
    with pytest.raises(OSError):
        os.kill(killed[0], 0)
    client.wait_for_workers(2, timeout=120)  # the next tests want both workers
    # the store is removed, the killed worker's half-written chunk files with it
    assert list(tmp_path.iterdir()) == []


def test_blocks_over_the_zarr_threshold_go_through_a_zarr_store_and_give_the_same_bits(
        client, small_blocks, tmp_path):
    import zarr

    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=4)
    n_unknowns = _unknowns(cage, 4)
    # blocks of 4 columns are over the threshold, the last block (2 columns) is not
    threshold = n_unknowns * 3 * 4
    seen = {}

    def progress(fraction, stage):
        stages.append(stage)
        for path in tmp_path.glob("hcvis-blocks-*/columns.zarr"):
            array = zarr.open_array(str(path), mode="r")
            seen["shape"], seen["chunks"], seen["dtype"] = array.shape, array.chunks, array.dtype

    stages: list[str] = []
    with dask.config.set({"hcvis.zarr-threshold": threshold, "hcvis.zarr-directory": str(tmp_path)}):
        remote = hcvis.harmonic_field(cage, level=4, client=client, progress=progress)
    assert any("11 blocks on" in s and s.endswith(", 10 through zarr") for s in stages)
    assert seen["shape"] == (n_unknowns, 42) and seen["chunks"][1] == 4
    assert seen["dtype"] == np.float32
    # bit for bit the in-process field (the docs claim 1e-12; the arithmetic is the same)
    np.testing.assert_array_equal(remote.store.values, local.store.values)
    assert list(tmp_path.iterdir()) == []  # the store is removed


def test_a_worker_error_removes_the_zarr_store_and_drops_the_blocks(client, small_blocks, tmp_path):
    def break_workers():
        import hcvis._engine.dask as d

        def broken(*args):
            raise RuntimeError("this worker cannot assemble")

        d._saved_system, d._worker_system = d._worker_system, broken

    def mend_workers():
        import hcvis._engine.dask as d

        d._worker_system = d._saved_system

    client.run(break_workers)
    try:
        with dask.config.set({"hcvis.zarr-threshold": 0, "hcvis.zarr-directory": str(tmp_path)}):
            with pytest.raises(RuntimeError, match="cannot assemble"):
                hcvis.harmonic_field(icosphere(1), level=4, client=client)
    finally:
        client.run(mend_workers)
    assert _ours_on_the_scheduler(client) == []
    _wait_for_idle_workers(client)
    assert list(tmp_path.iterdir()) == []


def test_a_zarr_directory_the_workers_do_not_see(client, small_blocks, tmp_path):
    """Workers on other machines see another directory at the client's path: a directory
    the user chose is an error, the default one makes the workers return their blocks."""
    from hcvis.errors import HcvisInputError

    def blind_workers():
        import hcvis._engine.dask as d

        d._saved_marker, d._marker_text = d._marker_text, lambda path: None

    def mend_workers():
        import hcvis._engine.dask as d

        d._marker_text = d._saved_marker

    cage = icosphere(1)
    local = hcvis.harmonic_field(cage, level=4)
    client.run(blind_workers)
    try:
        with dask.config.set({"hcvis.zarr-threshold": 0, "hcvis.zarr-directory": str(tmp_path)}):
            with pytest.raises(HcvisInputError, match="is not the same directory on the Dask workers"):
                hcvis.harmonic_field(cage, level=4, client=client)
        assert list(tmp_path.iterdir()) == []
        stages: list[str] = []
        with dask.config.set({"hcvis.zarr-threshold": 0}):
            remote = hcvis.harmonic_field(cage, level=4, client=client,
                                          output=str(tmp_path / "f.vtkhdf"),
                                          progress=lambda f, s: stages.append(s))
    finally:
        client.run(mend_workers)
    assert not any("through zarr" in s for s in stages)
    np.testing.assert_array_equal(remote.store.values, local.store.values)
    assert list(tmp_path.iterdir()) == []


def test_compute_with_two_local_workers_writes_the_same_field(tmp_path, monkeypatch):
    from hcvis.cli import main

    s = pv.Icosphere(nsub=1)
    s.save(tmp_path / "ball.vtp")
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                 "-o", str(tmp_path / "one.vtkhdf")]) == 0
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q", "--workers", "2",
                 "-o", str(tmp_path / "two.vtkhdf")]) == 0
    one = hcvis.HarmonicField.load(tmp_path / "one.vtkhdf")
    two = hcvis.HarmonicField.load(tmp_path / "two.vtkhdf")
    np.testing.assert_array_equal(one.store.values, two.store.values)  # bit for bit
    # every block through zarr: the store is made beside the output, and removed
    from hcvis._engine.dask import BlockStore

    made = []
    create = BlockStore.create.__func__

    def recording(cls, directory, *args):
        made.append(directory)
        return create(cls, directory, *args)

    monkeypatch.setattr(BlockStore, "create", classmethod(recording))
    (tmp_path / "out").mkdir()
    with dask.config.set({"hcvis.zarr-threshold": 0}):
        assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                     "--workers", "2", "-o", str(tmp_path / "out" / "zarr.vtkhdf")]) == 0
    assert made == [str(tmp_path / "out")]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["zarr.vtkhdf"]
    three = hcvis.HarmonicField.load(tmp_path / "out" / "zarr.vtkhdf")
    np.testing.assert_array_equal(three.store.values, two.store.values)
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                 "--scheduler", "tcp://127.0.0.1:1", "-o", str(tmp_path / "x.vtkhdf")]) == 2
    assert not (tmp_path / "x.vtkhdf").exists()


def test_workers_that_cannot_fit_are_refused_before_any_block_is_sent(client, small_blocks):
    """Workers on one machine share its memory: their estimates add up."""
    from hcvis._engine.dask import worker_bytes

    cage = icosphere(1)
    threads = max(client.nthreads().values())
    need = worker_bytes(cage, 4, itemsize=4, block=4, threads=threads, returned=True)["peak"]

    def report(available):
        def patch():
            import hcvis._engine.limits as limits

            limits._saved = getattr(limits, "_saved", limits.available_bytes)
            limits.available_bytes = (lambda: available) if available else limits._saved
        return patch

    try:
        client.run(report(int(1.5 * need)))  # one worker would fit, two do not
        with pytest.raises(hcvis.ResourceError, match=r"for the 2 workers on 127\.0\.0\.1"):
            hcvis.harmonic_field(cage, level=4, client=client)
        assert _ours_on_the_scheduler(client) == []  # nothing was sent
        client.run(report(int(3 * need)))
        local = hcvis.harmonic_field(cage, level=4)
        remote = hcvis.harmonic_field(cage, level=4, client=client)
        np.testing.assert_array_equal(remote.store.values, local.store.values)
    finally:
        client.run(report(None))
