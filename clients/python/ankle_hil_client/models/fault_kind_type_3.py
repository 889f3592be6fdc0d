from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.fault_kind_type_3_kind import FaultKindType3Kind
from ..models.side_name import SideName

T = TypeVar("T", bound="FaultKindType3")


@_attrs_define
class FaultKindType3:
    """A valve stays in one position.

    Attributes:
        index (int): PMA index on that side, 0-based.
        kind (FaultKindType3Kind):
        open_ (bool): Stuck open (`true`) or closed.
        side (SideName): Side of the antagonistic drive.
    """

    index: int
    kind: FaultKindType3Kind
    open_: bool
    side: SideName
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        index = self.index

        kind = self.kind.value

        open_ = self.open_

        side = self.side.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "index": index,
                "kind": kind,
                "open": open_,
                "side": side,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        index = d.pop("index")

        kind = FaultKindType3Kind(d.pop("kind"))

        open_ = d.pop("open")

        side = SideName(d.pop("side"))

        fault_kind_type_3 = cls(
            index=index,
            kind=kind,
            open_=open_,
            side=side,
        )

        fault_kind_type_3.additional_properties = d
        return fault_kind_type_3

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
