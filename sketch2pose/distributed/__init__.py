"""Running independent tasks (problems, episodes, labelling batches) on Ray."""

from sketch2pose.distributed.pool import DistributedError, Pool, TaskFailure

__all__ = ["DistributedError", "Pool", "TaskFailure"]
