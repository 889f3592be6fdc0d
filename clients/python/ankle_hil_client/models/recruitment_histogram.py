from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="RecruitmentHistogram")


@_attrs_define
class RecruitmentHistogram:
    """Samples per recruited count, per side: `side_a[n]` = number of samples
    with n_A = n (n = 0..=4; index 4 also holds any larger count).

        Attributes:
            side_a (list[int]): Samples per n_A.
            side_b (list[int]): Samples per n_B.
    """

    side_a: list[int]
    side_b: list[int]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        side_a = self.side_a

        side_b = self.side_b

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "side_a": side_a,
                "side_b": side_b,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        side_a = cast(list[int], d.pop("side_a"))

        side_b = cast(list[int], d.pop("side_b"))

        recruitment_histogram = cls(
            side_a=side_a,
            side_b=side_b,
        )

        recruitment_histogram.additional_properties = d
        return recruitment_histogram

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
