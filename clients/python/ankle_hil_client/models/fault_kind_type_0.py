from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.fault_kind_type_0_kind import FaultKindType0Kind

T = TypeVar("T", bound="FaultKindType0")


@_attrs_define
class FaultKindType0:
    """Flip a bit in this many of every million MCU → host frames.

    Attributes:
        kind (FaultKindType0Kind):
        per_million (int): Frames per million.
    """

    kind: FaultKindType0Kind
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
        kind = FaultKindType0Kind(d.pop("kind"))

        per_million = d.pop("per_million")

        fault_kind_type_0 = cls(
            kind=kind,
            per_million=per_million,
        )

        fault_kind_type_0.additional_properties = d
        return fault_kind_type_0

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
