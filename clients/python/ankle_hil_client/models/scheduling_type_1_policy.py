from enum import StrEnum


class SchedulingType1Policy(StrEnum):
    NORMAL = "normal"

    def __str__(self) -> str:
        return str(self.value)
