from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="ReleaseRequest")


@_attrs_define
class ReleaseRequest:
    """`DELETE /benches/{id}/lease` body.

    Attributes:
        holder (str): Who holds the lease. Example: alice.
    """

    holder: str

    def to_dict(self) -> dict[str, Any]:
        holder = self.holder

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "holder": holder,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        holder = d.pop("holder")

        release_request = cls(
            holder=holder,
        )

        return release_request
