from enum import StrEnum


class FaultKindType1Kind(StrEnum):
    DROP_FRAMES = "drop_frames"

    def __str__(self) -> str:
        return str(self.value)
