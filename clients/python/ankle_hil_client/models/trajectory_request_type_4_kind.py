from enum import StrEnum


class TrajectoryRequestType4Kind(StrEnum):
    POINTS = "points"

    def __str__(self) -> str:
        return str(self.value)
