from enum import StrEnum


class LinkState(StrEnum):
    CONNECTED = "connected"
    CONNECTING = "connecting"
    DISCONNECTED = "disconnected"
    STALE = "stale"

    def __str__(self) -> str:
        return str(self.value)
