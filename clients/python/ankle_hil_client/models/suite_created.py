from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.suite_run_ref import SuiteRunRef


T = TypeVar("T", bound="SuiteCreated")


@_attrs_define
class SuiteCreated:
    """`POST /suites` answer.

    Attributes:
        id (int): Suite id.
        name (str): Suite name.
        runs (list[SuiteRunRef]): Each entry and its run.
    """

    id: int
    name: str
    runs: list[SuiteRunRef]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        id = self.id

        name = self.name

        runs = []
        for runs_item_data in self.runs:
            runs_item = runs_item_data.to_dict()
            runs.append(runs_item)

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "id": id,
                "name": name,
                "runs": runs,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.suite_run_ref import SuiteRunRef

        d = dict(src_dict)
        id = d.pop("id")

        name = d.pop("name")

        runs = []
        _runs = d.pop("runs")
        for runs_item_data in _runs:
            runs_item = SuiteRunRef.from_dict(runs_item_data)

            runs.append(runs_item)

        suite_created = cls(
            id=id,
            name=name,
            runs=runs,
        )

        suite_created.additional_properties = d
        return suite_created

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
