from enum import StrEnum


class OnInterrupt(StrEnum):
    REPORT = "report"
    REQUEUE = "requeue"

    def __str__(self) -> str:
        return str(self.value)
