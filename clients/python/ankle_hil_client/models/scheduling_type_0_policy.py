from enum import StrEnum


class SchedulingType0Policy(StrEnum):
    FIFO = "fifo"

    def __str__(self) -> str:
        return str(self.value)
