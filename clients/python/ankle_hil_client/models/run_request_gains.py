from enum import StrEnum


class RunRequestGains(StrEnum):
    EXPERIMENT = "experiment"
    SIMULATION = "simulation"

    def __str__(self) -> str:
        return str(self.value)
