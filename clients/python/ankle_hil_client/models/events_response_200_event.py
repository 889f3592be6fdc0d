from enum import StrEnum


class EventsResponse200Event(StrEnum):
    BENCH = "bench"
    LAGGED = "lagged"
    LINK = "link"
    RUN = "run"
    SAMPLE = "sample"

    def __str__(self) -> str:
        return str(self.value)
