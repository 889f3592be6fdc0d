from enum import StrEnum


class FaultKindType3Kind(StrEnum):
    STUCK_VALVE = "stuck_valve"

    def __str__(self) -> str:
        return str(self.value)
