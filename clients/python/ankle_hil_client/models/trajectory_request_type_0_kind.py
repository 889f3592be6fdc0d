from enum import StrEnum


class TrajectoryRequestType0Kind(StrEnum):
    SINE = "sine"

    def __str__(self) -> str:
        return str(self.value)
