from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.run_event import RunEvent
    from ..models.run_event_summary_by_kind import RunEventSummaryByKind


T = TypeVar("T", bound="RunEventSummary")


@_attrs_define
class RunEventSummary:
    """A small summary of a run's event log.

    Attributes:
        by_kind (RunEventSummaryByKind): Stored events per kind.
        folded (int): Events of the run that were not stored, beyond the run's bound (a
            device flooding `Log` frames): their count.
        latest (list[RunEvent]): The last few stored events (at most 10), oldest first.
        total (int): Events stored (at most [`MAX_RUN_EVENTS`] plus the folding note).
    """

    by_kind: RunEventSummaryByKind
    folded: int
    latest: list[RunEvent]
    total: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        by_kind = self.by_kind.to_dict()

        folded = self.folded

        latest = []
        for latest_item_data in self.latest:
            latest_item = latest_item_data.to_dict()
            latest.append(latest_item)

        total = self.total

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "by_kind": by_kind,
                "folded": folded,
                "latest": latest,
                "total": total,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.run_event import RunEvent
        from ..models.run_event_summary_by_kind import RunEventSummaryByKind

        d = dict(src_dict)
        by_kind = RunEventSummaryByKind.from_dict(d.pop("by_kind"))

        folded = d.pop("folded")

        latest = []
        _latest = d.pop("latest")
        for latest_item_data in _latest:
            latest_item = RunEvent.from_dict(latest_item_data)

            latest.append(latest_item)

        total = d.pop("total")

        run_event_summary = cls(
            by_kind=by_kind,
            folded=folded,
            latest=latest,
            total=total,
        )

        run_event_summary.additional_properties = d
        return run_event_summary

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
