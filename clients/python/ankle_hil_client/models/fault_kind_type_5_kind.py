from enum import StrEnum


class FaultKindType5Kind(StrEnum):
    ENCODER_GLITCH = "encoder_glitch"

    def __str__(self) -> str:
        return str(self.value)
