from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="PointRequest")


@_attrs_define
class PointRequest:
    """One vertex of a [`TrajectoryRequest::Points`] table.

    Attributes:
        angle_deg (float): Desired angle, degrees.
        t_s (float): Time since start, seconds.
    """

    angle_deg: float
    t_s: float

    def to_dict(self) -> dict[str, Any]:
        angle_deg = self.angle_deg

        t_s = self.t_s

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "angle_deg": angle_deg,
                "t_s": t_s,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angle_deg = d.pop("angle_deg")

        t_s = d.pop("t_s")

        point_request = cls(
            angle_deg=angle_deg,
            t_s=t_s,
        )

        return point_request
