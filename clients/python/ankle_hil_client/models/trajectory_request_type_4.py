from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.trajectory_request_type_4_kind import TrajectoryRequestType4Kind

if TYPE_CHECKING:
    from ..models.point_request import PointRequest


T = TypeVar("T", bound="TrajectoryRequestType4")


@_attrs_define
class TrajectoryRequestType4:
    """Piecewise-linear table of points (sent to the MCU in chunks).

    Attributes:
        duration_s (float): Run length, seconds (θd holds after the last point).
        kind (TrajectoryRequestType4Kind):
        points (list[PointRequest]): Vertices, strictly increasing in time.
    """

    duration_s: float
    kind: TrajectoryRequestType4Kind
    points: list[PointRequest]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        duration_s = self.duration_s

        kind = self.kind.value

        points = []
        for points_item_data in self.points:
            points_item = points_item_data.to_dict()
            points.append(points_item)

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "duration_s": duration_s,
                "kind": kind,
                "points": points,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.point_request import PointRequest

        d = dict(src_dict)
        duration_s = d.pop("duration_s")

        kind = TrajectoryRequestType4Kind(d.pop("kind"))

        points = []
        _points = d.pop("points")
        for points_item_data in _points:
            points_item = PointRequest.from_dict(points_item_data)

            points.append(points_item)

        trajectory_request_type_4 = cls(
            duration_s=duration_s,
            kind=kind,
            points=points,
        )

        trajectory_request_type_4.additional_properties = d
        return trajectory_request_type_4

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
