from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.fault_kind_type_4_kind import FaultKindType4Kind
from ..models.side_name import SideName

T = TypeVar("T", bound="FaultKindType4")


@_attrs_define
class FaultKindType4:
    """A PMA leaks through an extra orifice.

    Attributes:
        index (int): PMA index on that side, 0-based.
        kind (FaultKindType4Kind):
        leak_orifice_mm (float): Leak orifice diameter, millimetres.
        side (SideName): Side of the antagonistic drive.
    """

    index: int
    kind: FaultKindType4Kind
    leak_orifice_mm: float
    side: SideName
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        index = self.index

        kind = self.kind.value

        leak_orifice_mm = self.leak_orifice_mm

        side = self.side.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "index": index,
                "kind": kind,
                "leak_orifice_mm": leak_orifice_mm,
                "side": side,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        index = d.pop("index")

        kind = FaultKindType4Kind(d.pop("kind"))

        leak_orifice_mm = d.pop("leak_orifice_mm")

        side = SideName(d.pop("side"))

        fault_kind_type_4 = cls(
            index=index,
            kind=kind,
            leak_orifice_mm=leak_orifice_mm,
            side=side,
        )

        fault_kind_type_4.additional_properties = d
        return fault_kind_type_4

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
