from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.run_event import RunEvent


T = TypeVar("T", bound="RunEventPage")


@_attrs_define
class RunEventPage:
    """A page of a run's event log, oldest first.

    Attributes:
        events (list[RunEvent]): The events of this page.
        folded (int): Events of the run not stored, beyond its bound (counted, see
            [`RunEventSummary::folded`]).
        page (int): Page number, from 1.
        per_page (int): Events per page.
        total (int): Events stored.
    """

    events: list[RunEvent]
    folded: int
    page: int
    per_page: int
    total: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        events = []
        for events_item_data in self.events:
            events_item = events_item_data.to_dict()
            events.append(events_item)

        folded = self.folded

        page = self.page

        per_page = self.per_page

        total = self.total

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "events": events,
                "folded": folded,
                "page": page,
                "per_page": per_page,
                "total": total,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.run_event import RunEvent

        d = dict(src_dict)
        events = []
        _events = d.pop("events")
        for events_item_data in _events:
            events_item = RunEvent.from_dict(events_item_data)

            events.append(events_item)

        folded = d.pop("folded")

        page = d.pop("page")

        per_page = d.pop("per_page")

        total = d.pop("total")

        run_event_page = cls(
            events=events,
            folded=folded,
            page=page,
            per_page=per_page,
            total=total,
        )

        run_event_page.additional_properties = d
        return run_event_page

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
