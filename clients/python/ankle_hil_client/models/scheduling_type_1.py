from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.scheduling_type_1_policy import SchedulingType1Policy

T = TypeVar("T", bound="SchedulingType1")


@_attrs_define
class SchedulingType1:
    """The normal time-sharing policy.

    Attributes:
        policy (SchedulingType1Policy):
        reason (str): Why not real-time (the OS refused it, or it was not asked for).
    """

    policy: SchedulingType1Policy
    reason: str
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        policy = self.policy.value

        reason = self.reason

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "policy": policy,
                "reason": reason,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        policy = SchedulingType1Policy(d.pop("policy"))

        reason = d.pop("reason")

        scheduling_type_1 = cls(
            policy=policy,
            reason=reason,
        )

        scheduling_type_1.additional_properties = d
        return scheduling_type_1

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
