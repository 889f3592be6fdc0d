from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="LeaseRequest")


@_attrs_define
class LeaseRequest:
    """`POST /benches/{id}/lease` body.

    Attributes:
        duration_s (int): How long, seconds.
        holder (str): Who takes the lease (runs submitted by anyone else are refused). Example: alice.
        why (str | Unset): Why (shown to whoever is refused). Example: calibration.
    """

    duration_s: int
    holder: str
    why: str | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        duration_s = self.duration_s

        holder = self.holder

        why = self.why

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "duration_s": duration_s,
                "holder": holder,
            }
        )
        if why is not UNSET:
            field_dict["why"] = why

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        duration_s = d.pop("duration_s")

        holder = d.pop("holder")

        why = d.pop("why", UNSET)

        lease_request = cls(
            duration_s=duration_s,
            holder=holder,
            why=why,
        )

        return lease_request
