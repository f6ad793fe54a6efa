"""One BLAS thread per process.

NumPy's and SciPy's OpenBLAS start one thread per core by default. The benchmark already runs
one episode per core (``--jobs``), so every worker's BLAS threads then compete with the other
workers for the same cores, and OpenBLAS's threads wait for each other by spinning: measured on
the 2-core machine with two processes side by side, ten evaluations of a PUMA episode's metrics
(their least-squares detrending is the BLAS call) took 0.22–0.81 s with the default threads and
0.048 s with one. The values are the same bit for bit either way (checked on the PUMA, Panda
and XY-table metrics), so the limit changes the time only.

:func:`one_blas_thread` is called where a process starts to run episodes: the command line
(:func:`bench.cli.main.main`; the worker processes it forks inherit the limit) and each worker
of the suite's pool. Dask's workers get one BLAS thread from Dask itself (its nanny sets
``OPENBLAS_NUM_THREADS=1``).
"""

from __future__ import annotations


def one_blas_thread() -> None:
    """Limit the BLAS libraries loaded in this process to one thread each (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")
