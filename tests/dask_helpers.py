"""A real ``distributed.LocalCluster`` (worker processes) for the executor tests.

The tests that use it skip when the ``dask`` extra is not installed; ``.ci/run`` installs it and
requires them to run (docs/testing.md).
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def local_cluster():
    """``(cluster, ExecutorSettings on its scheduler)``: two single-threaded worker processes."""
    distributed = pytest.importorskip("distributed")
    from mountopt.executor import ExecutorSettings

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
    try:
        yield cluster, ExecutorSettings("dask", scheduler=cluster.scheduler_address)
    finally:
        from mountopt import executor

        client = executor._CLIENTS.pop(cluster.scheduler_address, None)
        if client is not None:
            client.close()
        cluster.close()
