from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.pruned_file import PrunedFile


T = TypeVar("T", bound="RetentionView")


@_attrs_define
class RetentionView:
    """What retention removed, newest first.

    Attributes:
        pruned (list[PrunedFile]): The newest 1000 files removed.
    """

    pruned: list[PrunedFile]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        pruned = []
        for pruned_item_data in self.pruned:
            pruned_item = pruned_item_data.to_dict()
            pruned.append(pruned_item)

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "pruned": pruned,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.pruned_file import PrunedFile

        d = dict(src_dict)
        pruned = []
        _pruned = d.pop("pruned")
        for pruned_item_data in _pruned:
            pruned_item = PrunedFile.from_dict(pruned_item_data)

            pruned.append(pruned_item)

        retention_view = cls(
            pruned=pruned,
        )

        retention_view.additional_properties = d
        return retention_view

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
