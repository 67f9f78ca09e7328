"""Basins and slope maps on this machine's processes, on Dask (local schedulers and a 2-process
LocalCluster) equal the serial path bit for bit; without Dask the local path still works and a
scheduler request says what to install."""

import functools
import math
import sys

import numpy as np
import pytest

import bipedlab.passive.analysis.basins as B
from bipedlab.errors import OptionalDependencyError, ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.analysis import distributed as D
from bipedlab.passive.analysis import newton_fixed_point
from bipedlab.passive.dynamics import walk_batch
from bipedlab.passive.models import TorsoWalker

KW = dict(
    plane="th3,dth3", span=(0.01, 0.1), grid=(7, 5), steps=30, gain=paper000.GAIN, tile_size=6
)


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def x_star(model):
    return newton_fixed_point(model, paper000.STATE, 0.05, tol=1e-12)


@pytest.fixture(scope="module")
def serial(model, x_star):
    return B.basin(model, 0.05, x_star, **KW)


def _same(a, b):
    return all(
        np.array_equal(getattr(a, n), getattr(b, n))
        for n in ("steps", "codes", "distance", "converged")
    )


def step_time(x_star, slope):
    """A slope task: the step time from the gait state on another slope (section-corrected)."""
    model = TorsoWalker()
    x = np.array(x_star, dtype=float)
    x[1] = 2 * slope - x[0]
    w = walk_batch(model, x[None, :], slope, 1)
    t, codes = w.time, w.codes
    return float(t[0]), int(codes[0])


def test_local_dask_schedulers_equal_the_serial_path(model, x_star, serial):
    pytest.importorskip("dask")
    assert serial.converged.any() and (serial.steps < 30).any()  # a mixed basin: a real check
    for sched in ("threads", "synchronous"):
        assert _same(B.basin(model, 0.05, x_star, scheduler=sched, **KW), serial), sched


def test_a_pool_of_two_processes_gives_the_same_bits(model, x_star, serial, tmp_path):
    out = tmp_path / "b.npz"
    seen = []
    got = B.basin(
        model, 0.05, x_star, workers=2, out=out, on_tile=lambda d, n: seen.append(d), **KW
    )
    assert _same(got, serial) and out.exists()
    assert seen[-1] == serial.spec.n_tiles == 6
    assert D.map_slopes(math.sin, [0.04, 0.05, 0.06], workers=2) == [
        math.sin(s) for s in (0.04, 0.05, 0.06)
    ]
    with pytest.raises(ParameterError, match="workers"):
        B.basin(model, 0.05, x_star, workers=0, **KW)


def test_a_local_cluster_of_two_processes_gives_the_same_bits(model, x_star, serial, tmp_path):
    pytest.importorskip("distributed")
    import cloudpickle
    from distributed import LocalCluster

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import tests
    slopes = [0.03, 0.04, 0.05, 0.06]
    task = functools.partial(step_time, tuple(x_star))
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster:
        address = cluster.scheduler_address
        out = tmp_path / "b.npz"
        got = B.basin(model, 0.05, x_star, scheduler=address, out=out, **KW)
        assert _same(got, serial) and out.exists()
        on_cluster = D.map_slopes(task, slopes, scheduler=address)
        D.client(address).close()
    assert on_cluster == [step_time(tuple(x_star), s) for s in slopes]
    assert on_cluster[2][1] == 0 and on_cluster[2][0] == pytest.approx(0.7175, abs=1e-3)


def test_map_slopes_keeps_order_and_reports_each_result():
    seen = []
    out = D.map_slopes(float.__neg__, [0.1, 0.2, 0.3], on_result=lambda i, r: seen.append(i))
    assert out == [-0.1, -0.2, -0.3] and sorted(seen) == [0, 1, 2]
    assert D.map_slopes(float.__neg__, [0.1, 0.2], scheduler=None) == [-0.1, -0.2]


def test_bad_scheduler_is_a_parameter_error():
    with pytest.raises(ParameterError, match="scheduler"):
        D.parse_scheduler("localhost:8786")
    with pytest.raises(ParameterError, match="scheduler"):
        D.parse_scheduler(12)


def test_without_dask_the_local_path_works_and_a_scheduler_needs_the_extra(
    model, x_star, serial, monkeypatch
):
    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # import dask -> ImportError
    assert not D.dask_available()
    assert _same(B.basin(model, 0.05, x_star, **KW), serial)
    assert D.map_slopes(float.__neg__, [0.1, 0.2]) == [-0.1, -0.2]
    with pytest.raises(OptionalDependencyError, match=r"bipedlab\[dask\]"):
        B.basin(model, 0.05, x_star, scheduler="tcp://127.0.0.1:8786", **KW)
    with pytest.raises(OptionalDependencyError, match="dask"):
        D.map_slopes(float.__neg__, [0.1, 0.2], scheduler="threads")
