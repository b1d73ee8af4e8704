"""The preload of a batch's Dask ``LocalCluster`` workers (distributed's worker
``preload``): :func:`dask_setup` runs in each worker process as it starts, before it takes
a task, and makes it a batch worker (:func:`renderlab.batch.worker.start_worker`: SIGINT
and SIGTERM ignored, killed when the batch process dies). The batch's pid comes in the
worker's environment (:data:`PARENT_VARIABLE`); the workers of a running scheduler are
not the batch's children and do not load this.
"""

from __future__ import annotations

import os

__all__ = ["dask_setup", "PARENT_VARIABLE"]

#: The environment variable naming the batch process's pid.
PARENT_VARIABLE = "RENDERLAB_BATCH_PARENT"


def dask_setup(worker) -> None:
    """Distributed's preload hook: set up this worker process for the batch."""
    parent = os.environ.get(PARENT_VARIABLE, "")
    if parent.isdigit():
        from renderlab.batch.worker import start_worker

        start_worker(int(parent))
