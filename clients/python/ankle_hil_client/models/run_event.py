from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.run_event_kind import RunEventKind
from ..types import UNSET, Unset

T = TypeVar("T", bound="RunEvent")


@_attrs_define
class RunEvent:
    """An entry of a run's event log (state changes, faults, operator actions).

    Attributes:
        at (str): Host time, RFC 3339.
        kind (RunEventKind): What a run event is about.
        text (str): Human-readable text.
        bench_time_us (int | None | Unset): Bench (MCU) time, microseconds, when known.
    """

    at: str
    kind: RunEventKind
    text: str
    bench_time_us: int | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        at = self.at

        kind = self.kind.value

        text = self.text

        bench_time_us: int | None | Unset
        if isinstance(self.bench_time_us, Unset):
            bench_time_us = UNSET
        else:
            bench_time_us = self.bench_time_us

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "at": at,
                "kind": kind,
                "text": text,
            }
        )
        if bench_time_us is not UNSET:
            field_dict["bench_time_us"] = bench_time_us

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        at = d.pop("at")

        kind = RunEventKind(d.pop("kind"))

        text = d.pop("text")

        def _parse_bench_time_us(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        bench_time_us = _parse_bench_time_us(d.pop("bench_time_us", UNSET))

        run_event = cls(
            at=at,
            kind=kind,
            text=text,
            bench_time_us=bench_time_us,
        )

        run_event.additional_properties = d
        return run_event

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
