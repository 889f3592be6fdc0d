from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..models.on_interrupt import OnInterrupt
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.suite_entry_request import SuiteEntryRequest


T = TypeVar("T", bound="SuiteRequest")


@_attrs_define
class SuiteRequest:
    """`POST /suites` body (what `ankle-daemon suite FILE` sends, from
    `suite_file`).

        Attributes:
            name (str): Suite name. Example: paper.
            runs (list[SuiteEntryRequest]): The runs, in order (1 to 1000).
            on_interrupt (OnInterrupt | Unset): What a suite does with a run that ends `interrupted`.
    """

    name: str
    runs: list[SuiteEntryRequest]
    on_interrupt: OnInterrupt | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        name = self.name

        runs = []
        for runs_item_data in self.runs:
            runs_item = runs_item_data.to_dict()
            runs.append(runs_item)

        on_interrupt: str | Unset = UNSET
        if not isinstance(self.on_interrupt, Unset):
            on_interrupt = self.on_interrupt.value

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "name": name,
                "runs": runs,
            }
        )
        if on_interrupt is not UNSET:
            field_dict["on_interrupt"] = on_interrupt

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.suite_entry_request import SuiteEntryRequest

        d = dict(src_dict)
        name = d.pop("name")

        runs = []
        _runs = d.pop("runs")
        for runs_item_data in _runs:
            runs_item = SuiteEntryRequest.from_dict(runs_item_data)

            runs.append(runs_item)

        _on_interrupt = d.pop("on_interrupt", UNSET)
        on_interrupt: OnInterrupt | Unset
        if isinstance(_on_interrupt, Unset):
            on_interrupt = UNSET
        else:
            on_interrupt = OnInterrupt(_on_interrupt)

        suite_request = cls(
            name=name,
            runs=runs,
            on_interrupt=on_interrupt,
        )

        return suite_request
