from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.fault_kind_type_1_kind import FaultKindType1Kind

T = TypeVar("T", bound="FaultKindType1")


@_attrs_define
class FaultKindType1:
    """Drop this many of every million MCU → host frames.

    Attributes:
        kind (FaultKindType1Kind):
        per_million (int): Frames per million.
    """

    kind: FaultKindType1Kind
    per_million: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        kind = self.kind.value

        per_million = self.per_million

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "kind": kind,
                "per_million": per_million,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        kind = FaultKindType1Kind(d.pop("kind"))

        per_million = d.pop("per_million")

        fault_kind_type_1 = cls(
            kind=kind,
            per_million=per_million,
        )

        fault_kind_type_1.additional_properties = d
        return fault_kind_type_1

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
