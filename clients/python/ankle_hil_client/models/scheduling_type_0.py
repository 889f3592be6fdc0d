from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.scheduling_type_0_policy import SchedulingType0Policy

T = TypeVar("T", bound="SchedulingType0")


@_attrs_define
class SchedulingType0:
    """Real-time, first-in first-out, at this priority.

    Attributes:
        policy (SchedulingType0Policy):
        priority (int): `SCHED_FIFO` priority (1..=99).
    """

    policy: SchedulingType0Policy
    priority: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        policy = self.policy.value

        priority = self.priority

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "policy": policy,
                "priority": priority,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        policy = SchedulingType0Policy(d.pop("policy"))

        priority = d.pop("priority")

        scheduling_type_0 = cls(
            policy=policy,
            priority=priority,
        )

        scheduling_type_0.additional_properties = d
        return scheduling_type_0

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
