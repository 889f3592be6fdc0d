from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.trajectory_request_type_2_kind import TrajectoryRequestType2Kind

T = TypeVar("T", bound="TrajectoryRequestType2")


@_attrs_define
class TrajectoryRequestType2:
    """θd moves from `from_deg` towards `to_deg` at `rate_deg_s`, then holds.

    Attributes:
        duration_s (float): Run length, seconds.
        from_deg (float): Start angle, degrees.
        kind (TrajectoryRequestType2Kind):
        rate_deg_s (float): Rate magnitude, degrees per second.
        to_deg (float): End angle, degrees.
    """

    duration_s: float
    from_deg: float
    kind: TrajectoryRequestType2Kind
    rate_deg_s: float
    to_deg: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        duration_s = self.duration_s

        from_deg = self.from_deg

        kind = self.kind.value

        rate_deg_s = self.rate_deg_s

        to_deg = self.to_deg

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "duration_s": duration_s,
                "from_deg": from_deg,
                "kind": kind,
                "rate_deg_s": rate_deg_s,
                "to_deg": to_deg,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        duration_s = d.pop("duration_s")

        from_deg = d.pop("from_deg")

        kind = TrajectoryRequestType2Kind(d.pop("kind"))

        rate_deg_s = d.pop("rate_deg_s")

        to_deg = d.pop("to_deg")

        trajectory_request_type_2 = cls(
            duration_s=duration_s,
            from_deg=from_deg,
            kind=kind,
            rate_deg_s=rate_deg_s,
            to_deg=to_deg,
        )

        trajectory_request_type_2.additional_properties = d
        return trajectory_request_type_2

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
