from enum import StrEnum


class TrajectoryRequestType1Kind(StrEnum):
    STEP = "step"

    def __str__(self) -> str:
        return str(self.value)
