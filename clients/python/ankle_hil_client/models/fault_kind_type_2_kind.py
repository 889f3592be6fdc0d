from enum import StrEnum


class FaultKindType2Kind(StrEnum):
    MCU_RESET = "mcu_reset"

    def __str__(self) -> str:
        return str(self.value)
