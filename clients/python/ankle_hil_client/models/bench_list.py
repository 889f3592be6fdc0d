from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.bench_row import BenchRow


T = TypeVar("T", bound="BenchList")


@_attrs_define
class BenchList:
    """`GET /benches` answer.

    Attributes:
        benches (list[BenchRow]): Every bench of the lab, by id.
    """

    benches: list[BenchRow]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        benches = []
        for benches_item_data in self.benches:
            benches_item = benches_item_data.to_dict()
            benches.append(benches_item)

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "benches": benches,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.bench_row import BenchRow

        d = dict(src_dict)
        benches = []
        _benches = d.pop("benches")
        for benches_item_data in _benches:
            benches_item = BenchRow.from_dict(benches_item_data)

            benches.append(benches_item)

        bench_list = cls(
            benches=benches,
        )

        bench_list.additional_properties = d
        return bench_list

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
