from enum import StrEnum


class TrajectoryRequestType2Kind(StrEnum):
    RAMP = "ramp"

    def __str__(self) -> str:
        return str(self.value)
