from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

if TYPE_CHECKING:
    from ..models.run_request import RunRequest


T = TypeVar("T", bound="SuiteEntryRequest")


@_attrs_define
class SuiteEntryRequest:
    """One run of a suite.

    Attributes:
        name (str): Entry name, unique in the suite. Example: case-1-sine.
        request (RunRequest): `POST /api/v1/runs` body: what to run on the bench.
    """

    name: str
    request: RunRequest

    def to_dict(self) -> dict[str, Any]:
        name = self.name

        request = self.request.to_dict()

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "name": name,
                "request": request,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.run_request import RunRequest

        d = dict(src_dict)
        name = d.pop("name")

        request = RunRequest.from_dict(d.pop("request"))

        suite_entry_request = cls(
            name=name,
            request=request,
        )

        return suite_entry_request
