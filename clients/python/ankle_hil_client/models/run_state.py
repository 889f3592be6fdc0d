from enum import StrEnum


class RunState(StrEnum):
    ABORTED = "aborted"
    COMPLETED = "completed"
    FAILED = "failed"
    INTERRUPTED = "interrupted"
    QUEUED = "queued"
    RUNNING = "running"

    def __str__(self) -> str:
        return str(self.value)
