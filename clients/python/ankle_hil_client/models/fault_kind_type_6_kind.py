from enum import StrEnum


class FaultKindType6Kind(StrEnum):
    FROZEN_FORCE_SENSOR = "frozen_force_sensor"

    def __str__(self) -> str:
        return str(self.value)
