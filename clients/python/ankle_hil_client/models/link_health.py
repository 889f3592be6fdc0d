from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.link_state import LinkState
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.firmware_info import FirmwareInfo
    from ..models.link_history_entry import LinkHistoryEntry
    from ..models.link_totals import LinkTotals
    from ..models.scheduling_type_0 import SchedulingType0
    from ..models.scheduling_type_1 import SchedulingType1


T = TypeVar("T", bound="LinkHealth")


@_attrs_define
class LinkHealth:
    """State and health of the link.

    Attributes:
        connects (int): Successful handshakes so far.
        counters (LinkTotals): Counters of the link since the daemon started (all sessions).
        handshake_failures (int): Handshakes that failed (no answer, wrong version or fingerprint, refused).
        heartbeat_worst_gap_us (int): Longest time between two heartbeats the host sent in the current (or
            last) session, µs — the host's side of the MCU watchdog.
        history (list[LinkHistoryEntry]): The link's last events, oldest first (at most [`HISTORY_LEN`]).
        host_schema_fingerprint (str): Our schema fingerprint, hex.
        scheduling (SchedulingType0 | SchedulingType1): How a thread is scheduled.
        state (LinkState): Connection state of the link.
        target (str): Where the link goes (serial path or TCP address).
        connected_since (None | str | Unset): Since when the current session is up, RFC 3339.
        firmware (FirmwareInfo | None | Unset):
        last_error (None | str | Unset): Why the link last went down; cleared by the next successful
            handshake (it stays in `history`).
        rtt_us (int | None | Unset): Last round-trip time (command → Ack), µs.
        silent_ms (int | None | Unset): How long the MCU has not answered, ms, while `stale`.
    """

    connects: int
    counters: LinkTotals
    handshake_failures: int
    heartbeat_worst_gap_us: int
    history: list[LinkHistoryEntry]
    host_schema_fingerprint: str
    scheduling: SchedulingType0 | SchedulingType1
    state: LinkState
    target: str
    connected_since: None | str | Unset = UNSET
    firmware: FirmwareInfo | None | Unset = UNSET
    last_error: None | str | Unset = UNSET
    rtt_us: int | None | Unset = UNSET
    silent_ms: int | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.firmware_info import FirmwareInfo
        from ..models.scheduling_type_0 import SchedulingType0

        connects = self.connects

        counters = self.counters.to_dict()

        handshake_failures = self.handshake_failures

        heartbeat_worst_gap_us = self.heartbeat_worst_gap_us

        history = []
        for history_item_data in self.history:
            history_item = history_item_data.to_dict()
            history.append(history_item)

        host_schema_fingerprint = self.host_schema_fingerprint

        scheduling: dict[str, Any]
        if isinstance(self.scheduling, SchedulingType0):
            scheduling = self.scheduling.to_dict()
        else:
            scheduling = self.scheduling.to_dict()

        state = self.state.value

        target = self.target

        connected_since: None | str | Unset
        if isinstance(self.connected_since, Unset):
            connected_since = UNSET
        else:
            connected_since = self.connected_since

        firmware: dict[str, Any] | None | Unset
        if isinstance(self.firmware, Unset):
            firmware = UNSET
        elif isinstance(self.firmware, FirmwareInfo):
            firmware = self.firmware.to_dict()
        else:
            firmware = self.firmware

        last_error: None | str | Unset
        if isinstance(self.last_error, Unset):
            last_error = UNSET
        else:
            last_error = self.last_error

        rtt_us: int | None | Unset
        if isinstance(self.rtt_us, Unset):
            rtt_us = UNSET
        else:
            rtt_us = self.rtt_us

        silent_ms: int | None | Unset
        if isinstance(self.silent_ms, Unset):
            silent_ms = UNSET
        else:
            silent_ms = self.silent_ms

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "connects": connects,
                "counters": counters,
                "handshake_failures": handshake_failures,
                "heartbeat_worst_gap_us": heartbeat_worst_gap_us,
                "history": history,
                "host_schema_fingerprint": host_schema_fingerprint,
                "scheduling": scheduling,
                "state": state,
                "target": target,
            }
        )
        if connected_since is not UNSET:
            field_dict["connected_since"] = connected_since
        if firmware is not UNSET:
            field_dict["firmware"] = firmware
        if last_error is not UNSET:
            field_dict["last_error"] = last_error
        if rtt_us is not UNSET:
            field_dict["rtt_us"] = rtt_us
        if silent_ms is not UNSET:
            field_dict["silent_ms"] = silent_ms

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.firmware_info import FirmwareInfo
        from ..models.link_history_entry import LinkHistoryEntry
        from ..models.link_totals import LinkTotals
        from ..models.scheduling_type_0 import SchedulingType0
        from ..models.scheduling_type_1 import SchedulingType1

        d = dict(src_dict)
        connects = d.pop("connects")

        counters = LinkTotals.from_dict(d.pop("counters"))

        handshake_failures = d.pop("handshake_failures")

        heartbeat_worst_gap_us = d.pop("heartbeat_worst_gap_us")

        history = []
        _history = d.pop("history")
        for history_item_data in _history:
            history_item = LinkHistoryEntry.from_dict(history_item_data)

            history.append(history_item)

        host_schema_fingerprint = d.pop("host_schema_fingerprint")

        def _parse_scheduling(data: object) -> SchedulingType0 | SchedulingType1:
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_scheduling_type_0 = SchedulingType0.from_dict(data)

                return componentsschemas_scheduling_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_scheduling_type_1 = SchedulingType1.from_dict(data)

            return componentsschemas_scheduling_type_1

        scheduling = _parse_scheduling(d.pop("scheduling"))

        state = LinkState(d.pop("state"))

        target = d.pop("target")

        def _parse_connected_since(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        connected_since = _parse_connected_since(d.pop("connected_since", UNSET))

        def _parse_firmware(data: object) -> FirmwareInfo | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                firmware_type_1 = FirmwareInfo.from_dict(data)

                return firmware_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(FirmwareInfo | None | Unset, data)

        firmware = _parse_firmware(d.pop("firmware", UNSET))

        def _parse_last_error(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        last_error = _parse_last_error(d.pop("last_error", UNSET))

        def _parse_rtt_us(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        rtt_us = _parse_rtt_us(d.pop("rtt_us", UNSET))

        def _parse_silent_ms(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        silent_ms = _parse_silent_ms(d.pop("silent_ms", UNSET))

        link_health = cls(
            connects=connects,
            counters=counters,
            handshake_failures=handshake_failures,
            heartbeat_worst_gap_us=heartbeat_worst_gap_us,
            history=history,
            host_schema_fingerprint=host_schema_fingerprint,
            scheduling=scheduling,
            state=state,
            target=target,
            connected_since=connected_since,
            firmware=firmware,
            last_error=last_error,
            rtt_us=rtt_us,
            silent_ms=silent_ms,
        )

        link_health.additional_properties = d
        return link_health

    @property
    def additional_keys(self) -> list[str]:
        return list(self.additional_properties.keys())

    def __getitem__(self, key: str) -> Any:
        return self.additional_properties[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self.additional_properties[key] = value

    def __delitem__(self, key: str) -> None:
        del self.additional_properties[key]

    def __contains__(self, key: str) -> bool:
        return key in self.additional_properties
