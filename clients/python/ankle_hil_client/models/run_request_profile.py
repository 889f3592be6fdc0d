from enum import StrEnum


class RunRequestProfile(StrEnum):
    D_PMA = "d-pma"
    MULTI_PMA_2 = "multi-pma-2"
    MULTI_PMA_4 = "multi-pma-4"
    S_PMA = "s-pma"

    def __str__(self) -> str:
        return str(self.value)
