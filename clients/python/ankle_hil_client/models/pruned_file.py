from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="PrunedFile")


@_attrs_define
class PrunedFile:
    """A file retention removed.

    Attributes:
        bytes_ (int): Its size when removed, bytes.
        kind (str): `samples`, `recording` or `twin` (the twin's CSV).
        pruned_at (str): When, RFC 3339.
        rule (str): The rule: `keep-days` or `keep-gb`.
        run_id (int): The run it belonged to.
    """

    bytes_: int
    kind: str
    pruned_at: str
    rule: str
    run_id: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        bytes_ = self.bytes_

        kind = self.kind

        pruned_at = self.pruned_at

        rule = self.rule

        run_id = self.run_id

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "bytes": bytes_,
                "kind": kind,
                "pruned_at": pruned_at,
                "rule": rule,
                "run_id": run_id,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        bytes_ = d.pop("bytes")

        kind = d.pop("kind")

        pruned_at = d.pop("pruned_at")

        rule = d.pop("rule")

        run_id = d.pop("run_id")

        pruned_file = cls(
            bytes_=bytes_,
            kind=kind,
            pruned_at=pruned_at,
            rule=rule,
            run_id=run_id,
        )

        pruned_file.additional_properties = d
        return pruned_file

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
