from enum import StrEnum


class RunEventKind(StrEnum):
    BENCH = "bench"
    FAULT = "fault"
    LINK = "link"
    LOG = "log"
    OPERATOR = "operator"
    PROTOCOL = "protocol"
    RUN = "run"
    STATE = "state"

    def __str__(self) -> str:
        return str(self.value)
