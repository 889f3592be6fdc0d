from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.trajectory_request_type_1_kind import TrajectoryRequestType1Kind

T = TypeVar("T", bound="TrajectoryRequestType1")


@_attrs_define
class TrajectoryRequestType1:
    """θd = from before `at_s`, `to` afterwards.

    Attributes:
        at_s (float): Time of the step, seconds.
        duration_s (float): Run length, seconds.
        from_deg (float): Angle before the step, degrees.
        kind (TrajectoryRequestType1Kind):
        to_deg (float): Angle after the step, degrees.
    """

    at_s: float
    duration_s: float
    from_deg: float
    kind: TrajectoryRequestType1Kind
    to_deg: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        at_s = self.at_s

        duration_s = self.duration_s

        from_deg = self.from_deg

        kind = self.kind.value

        to_deg = self.to_deg

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "at_s": at_s,
                "duration_s": duration_s,
                "from_deg": from_deg,
                "kind": kind,
                "to_deg": to_deg,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        at_s = d.pop("at_s")

        duration_s = d.pop("duration_s")

        from_deg = d.pop("from_deg")

        kind = TrajectoryRequestType1Kind(d.pop("kind"))

        to_deg = d.pop("to_deg")

        trajectory_request_type_1 = cls(
            at_s=at_s,
            duration_s=duration_s,
            from_deg=from_deg,
            kind=kind,
            to_deg=to_deg,
        )

        trajectory_request_type_1.additional_properties = d
        return trajectory_request_type_1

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
