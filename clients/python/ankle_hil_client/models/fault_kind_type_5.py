from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.fault_kind_type_5_kind import FaultKindType5Kind

T = TypeVar("T", bound="FaultKindType5")


@_attrs_define
class FaultKindType5:
    """Add an offset to the encoder once.

    Attributes:
        counts (int): Offset, encoder counts.
        kind (FaultKindType5Kind):
    """

    counts: int
    kind: FaultKindType5Kind
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        counts = self.counts

        kind = self.kind.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "counts": counts,
                "kind": kind,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        counts = d.pop("counts")

        kind = FaultKindType5Kind(d.pop("kind"))

        fault_kind_type_5 = cls(
            counts=counts,
            kind=kind,
        )

        fault_kind_type_5.additional_properties = d
        return fault_kind_type_5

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
