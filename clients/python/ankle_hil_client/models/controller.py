from enum import StrEnum


class Controller(StrEnum):
    MODEL = "model"
    PAPER = "paper"

    def __str__(self) -> str:
        return str(self.value)
