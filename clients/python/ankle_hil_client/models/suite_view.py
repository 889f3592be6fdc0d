from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.on_interrupt import OnInterrupt
from ..models.suite_state import SuiteState
from ..models.suite_verdict import SuiteVerdict

if TYPE_CHECKING:
    from ..models.suite_counts import SuiteCounts
    from ..models.suite_entry_view import SuiteEntryView


T = TypeVar("T", bound="SuiteView")


@_attrs_define
class SuiteView:
    """Where a suite is: `GET /suites/{id}`.

    Attributes:
        counts (SuiteCounts): Entries by state of their current run (`requeued`: re-queues made).
        id (int): Suite id.
        name (str): Name.
        on_interrupt (OnInterrupt): What a suite does with a run that ends `interrupted`.
        runs (list[SuiteEntryView]): The entries, in order.
        state (SuiteState): Where a suite is.
        verdict (SuiteVerdict): What a suite's runs say together.
    """

    counts: SuiteCounts
    id: int
    name: str
    on_interrupt: OnInterrupt
    runs: list[SuiteEntryView]
    state: SuiteState
    verdict: SuiteVerdict
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        counts = self.counts.to_dict()

        id = self.id

        name = self.name

        on_interrupt = self.on_interrupt.value

        runs = []
        for runs_item_data in self.runs:
            runs_item = runs_item_data.to_dict()
            runs.append(runs_item)

        state = self.state.value

        verdict = self.verdict.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "counts": counts,
                "id": id,
                "name": name,
                "on_interrupt": on_interrupt,
                "runs": runs,
                "state": state,
                "verdict": verdict,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.suite_counts import SuiteCounts
        from ..models.suite_entry_view import SuiteEntryView

        d = dict(src_dict)
        counts = SuiteCounts.from_dict(d.pop("counts"))

        id = d.pop("id")

        name = d.pop("name")

        on_interrupt = OnInterrupt(d.pop("on_interrupt"))

        runs = []
        _runs = d.pop("runs")
        for runs_item_data in _runs:
            runs_item = SuiteEntryView.from_dict(runs_item_data)

            runs.append(runs_item)

        state = SuiteState(d.pop("state"))

        verdict = SuiteVerdict(d.pop("verdict"))

        suite_view = cls(
            counts=counts,
            id=id,
            name=name,
            on_interrupt=on_interrupt,
            runs=runs,
            state=state,
            verdict=verdict,
        )

        suite_view.additional_properties = d
        return suite_view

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
