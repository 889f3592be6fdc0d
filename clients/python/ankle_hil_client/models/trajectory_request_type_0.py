from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.trajectory_request_type_0_kind import TrajectoryRequestType0Kind
from ..types import UNSET, Unset

T = TypeVar("T", bound="TrajectoryRequestType0")


@_attrs_define
class TrajectoryRequestType0:
    """θd = offset + amplitude · sin(ω t).

    Attributes:
        amplitude_deg (float): Amplitude, degrees.
        duration_s (float): Run length, seconds.
        kind (TrajectoryRequestType0Kind):
        omega_rad_s (float): Angular frequency ω, rad/s.
        offset_deg (float | Unset): Offset, degrees.
    """

    amplitude_deg: float
    duration_s: float
    kind: TrajectoryRequestType0Kind
    omega_rad_s: float
    offset_deg: float | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        amplitude_deg = self.amplitude_deg

        duration_s = self.duration_s

        kind = self.kind.value

        omega_rad_s = self.omega_rad_s

        offset_deg = self.offset_deg

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "amplitude_deg": amplitude_deg,
                "duration_s": duration_s,
                "kind": kind,
                "omega_rad_s": omega_rad_s,
            }
        )
        if offset_deg is not UNSET:
            field_dict["offset_deg"] = offset_deg

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        amplitude_deg = d.pop("amplitude_deg")

        duration_s = d.pop("duration_s")

        kind = TrajectoryRequestType0Kind(d.pop("kind"))

        omega_rad_s = d.pop("omega_rad_s")

        offset_deg = d.pop("offset_deg", UNSET)

        trajectory_request_type_0 = cls(
            amplitude_deg=amplitude_deg,
            duration_s=duration_s,
            kind=kind,
            omega_rad_s=omega_rad_s,
            offset_deg=offset_deg,
        )

        trajectory_request_type_0.additional_properties = d
        return trajectory_request_type_0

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
