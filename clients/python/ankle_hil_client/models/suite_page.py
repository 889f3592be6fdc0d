from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.suite_summary import SuiteSummary


T = TypeVar("T", bound="SuitePage")


@_attrs_define
class SuitePage:
    """A page of suites, newest first.

    Attributes:
        page (int): Page number, from 1.
        per_page (int): Suites per page.
        suites (list[SuiteSummary]): The suites of this page.
        total (int): Suites in the store.
    """

    page: int
    per_page: int
    suites: list[SuiteSummary]
    total: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        page = self.page

        per_page = self.per_page

        suites = []
        for suites_item_data in self.suites:
            suites_item = suites_item_data.to_dict()
            suites.append(suites_item)

        total = self.total

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "page": page,
                "per_page": per_page,
                "suites": suites,
                "total": total,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.suite_summary import SuiteSummary

        d = dict(src_dict)
        page = d.pop("page")

        per_page = d.pop("per_page")

        suites = []
        _suites = d.pop("suites")
        for suites_item_data in _suites:
            suites_item = SuiteSummary.from_dict(suites_item_data)

            suites.append(suites_item)

        total = d.pop("total")

        suite_page = cls(
            page=page,
            per_page=per_page,
            suites=suites,
            total=total,
        )

        suite_page.additional_properties = d
        return suite_page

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
