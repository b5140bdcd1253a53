"""The campaign's embedded Dask cluster: worker processes of one thread each, and none of them spending the
GIL on a statistical profiler that nobody without the dashboard can see."""

from distributed import Client

from hexa_bench.campaign.engine import local_cluster


def test_the_embedded_clusters_workers_run_one_thread_each_and_no_profiler():
    cluster = local_cluster(1)
    try:
        with Client(cluster) as client:
            callbacks = client.run(lambda dask_worker: sorted(dask_worker.periodic_callbacks))
            threads = client.run(lambda dask_worker: dask_worker.state.nthreads)
    finally:
        cluster.close()
    assert list(threads.values()) == [1]
    (running,) = callbacks.values()
    assert 'heartbeat' in running  # the worker's own timers are there to be seen
    assert 'profile' not in running and 'profile-cycle' not in running
