from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.bench_view import BenchView
    from ..models.link_health import LinkHealth


T = TypeVar("T", bound="BenchStatus")


@_attrs_define
class BenchStatus:
    """`GET /bench` answer: the link and the run manager.

    Attributes:
        link (LinkHealth): State and health of the link.
        runs (BenchView): What `GET /api/v1/bench` shows of the run manager.
    """

    link: LinkHealth
    runs: BenchView
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        link = self.link.to_dict()

        runs = self.runs.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "link": link,
                "runs": runs,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.bench_view import BenchView
        from ..models.link_health import LinkHealth

        d = dict(src_dict)
        link = LinkHealth.from_dict(d.pop("link"))

        runs = BenchView.from_dict(d.pop("runs"))

        bench_status = cls(
            link=link,
            runs=runs,
        )

        bench_status.additional_properties = d
        return bench_status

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
