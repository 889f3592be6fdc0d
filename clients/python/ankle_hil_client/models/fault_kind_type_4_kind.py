from enum import StrEnum


class FaultKindType4Kind(StrEnum):
    LEAKING_PMA = "leaking_pma"

    def __str__(self) -> str:
        return str(self.value)
