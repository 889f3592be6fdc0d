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


T = TypeVar("T", bound="SuiteSummary")


@_attrs_define
class SuiteSummary:
    """One suite in `GET /suites`: its state, verdict and counts (its entries:
    `GET /suites/{id}`).

        Attributes:
            counts (SuiteCounts): Entries by state of their current run (`requeued`: re-queues made).
            created_at (str): When it was submitted, RFC 3339.
            id (int): Suite id.
            name (str): Name.
            on_interrupt (OnInterrupt): What a suite does with a run that ends `interrupted`.
            state (SuiteState): Where a suite is.
            verdict (SuiteVerdict): What a suite's runs say together.
    """

    counts: SuiteCounts
    created_at: str
    id: int
    name: str
    on_interrupt: OnInterrupt
    state: SuiteState
    verdict: SuiteVerdict
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        counts = self.counts.to_dict()

        created_at = self.created_at

        id = self.id

        name = self.name

        on_interrupt = self.on_interrupt.value

        state = self.state.value

        verdict = self.verdict.value

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "counts": counts,
                "created_at": created_at,
                "id": id,
                "name": name,
                "on_interrupt": on_interrupt,
                "state": state,
                "verdict": verdict,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.suite_counts import SuiteCounts

        d = dict(src_dict)
        counts = SuiteCounts.from_dict(d.pop("counts"))

        created_at = d.pop("created_at")

        id = d.pop("id")

        name = d.pop("name")

        on_interrupt = OnInterrupt(d.pop("on_interrupt"))

        state = SuiteState(d.pop("state"))

        verdict = SuiteVerdict(d.pop("verdict"))

        suite_summary = cls(
            counts=counts,
            created_at=created_at,
            id=id,
            name=name,
            on_interrupt=on_interrupt,
            state=state,
            verdict=verdict,
        )

        suite_summary.additional_properties = d
        return suite_summary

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
