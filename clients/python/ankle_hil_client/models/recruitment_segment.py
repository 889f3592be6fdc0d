from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="RecruitmentSegment")


@_attrs_define
class RecruitmentSegment:
    """An interval of constant recruitment, times relative to the first sample.

    `end_s` is the time of the sample where the count changed (the next
    segment's `start_s`), or of the last sample for the last segment.

        Attributes:
            end_s (float): End, s.
            n_a (int): PMAs recruited on side A during the segment.
            n_b (int): PMAs recruited on side B during the segment.
            start_s (float): Start, s.
    """

    end_s: float
    n_a: int
    n_b: int
    start_s: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        end_s = self.end_s

        n_a = self.n_a

        n_b = self.n_b

        start_s = self.start_s

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "end_s": end_s,
                "n_a": n_a,
                "n_b": n_b,
                "start_s": start_s,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        end_s = d.pop("end_s")

        n_a = d.pop("n_a")

        n_b = d.pop("n_b")

        start_s = d.pop("start_s")

        recruitment_segment = cls(
            end_s=end_s,
            n_a=n_a,
            n_b=n_b,
            start_s=start_s,
        )

        recruitment_segment.additional_properties = d
        return recruitment_segment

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
