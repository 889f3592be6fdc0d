from enum import StrEnum


class FaultKindType0Kind(StrEnum):
    CORRUPT_FRAMES = "corrupt_frames"

    def __str__(self) -> str:
        return str(self.value)
