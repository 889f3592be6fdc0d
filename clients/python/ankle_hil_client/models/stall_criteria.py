from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="StallCriteria")


@_attrs_define
class StallCriteria:
    """Thresholds of the stall rule (module docs). Reported beside the result so
    a stall figure is never read without its definition.

        Attributes:
            halt_speed_deg_per_s (float): The ankle counts as halted in a window when it moved slower than this, °/s.
            merge_gap_s (float): Halted windows closer than this are one halted run, s.
            min_duration_s (float): A halted run shorter than this is no stall, s.
            min_error_deg (float): A halted run is a stall only if |θd − θ| reached this inside it, degrees.
            window_s (float): Length of the sliding window the speed is judged over, s.
    """

    halt_speed_deg_per_s: float
    merge_gap_s: float
    min_duration_s: float
    min_error_deg: float
    window_s: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        halt_speed_deg_per_s = self.halt_speed_deg_per_s

        merge_gap_s = self.merge_gap_s

        min_duration_s = self.min_duration_s

        min_error_deg = self.min_error_deg

        window_s = self.window_s

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "halt_speed_deg_per_s": halt_speed_deg_per_s,
                "merge_gap_s": merge_gap_s,
                "min_duration_s": min_duration_s,
                "min_error_deg": min_error_deg,
                "window_s": window_s,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        halt_speed_deg_per_s = d.pop("halt_speed_deg_per_s")

        merge_gap_s = d.pop("merge_gap_s")

        min_duration_s = d.pop("min_duration_s")

        min_error_deg = d.pop("min_error_deg")

        window_s = d.pop("window_s")

        stall_criteria = cls(
            halt_speed_deg_per_s=halt_speed_deg_per_s,
            merge_gap_s=merge_gap_s,
            min_duration_s=min_duration_s,
            min_error_deg=min_error_deg,
            window_s=window_s,
        )

        stall_criteria.additional_properties = d
        return stall_criteria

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
