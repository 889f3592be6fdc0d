from enum import StrEnum


class TrajectoryRequestType3Kind(StrEnum):
    CHIRP = "chirp"

    def __str__(self) -> str:
        return str(self.value)
