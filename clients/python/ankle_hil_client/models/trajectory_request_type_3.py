from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.trajectory_request_type_3_kind import TrajectoryRequestType3Kind

T = TypeVar("T", bound="TrajectoryRequestType3")


@_attrs_define
class TrajectoryRequestType3:
    """Linear chirp θd = amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T))).

    Attributes:
        amplitude_deg (float): Amplitude, degrees.
        duration_s (float): Run length T, seconds.
        f0_hz (float): Start frequency, hertz.
        f1_hz (float): End frequency (reached at t = duration), hertz.
        kind (TrajectoryRequestType3Kind):
    """

    amplitude_deg: float
    duration_s: float
    f0_hz: float
    f1_hz: float
    kind: TrajectoryRequestType3Kind
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        amplitude_deg = self.amplitude_deg

        duration_s = self.duration_s

        f0_hz = self.f0_hz

        f1_hz = self.f1_hz

        kind = self.kind.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "amplitude_deg": amplitude_deg,
                "duration_s": duration_s,
                "f0_hz": f0_hz,
                "f1_hz": f1_hz,
                "kind": kind,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        amplitude_deg = d.pop("amplitude_deg")

        duration_s = d.pop("duration_s")

        f0_hz = d.pop("f0_hz")

        f1_hz = d.pop("f1_hz")

        kind = TrajectoryRequestType3Kind(d.pop("kind"))

        trajectory_request_type_3 = cls(
            amplitude_deg=amplitude_deg,
            duration_s=duration_s,
            f0_hz=f0_hz,
            f1_hz=f1_hz,
            kind=kind,
        )

        trajectory_request_type_3.additional_properties = d
        return trajectory_request_type_3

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
