from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="SuiteCounts")


@_attrs_define
class SuiteCounts:
    """Entries by state of their current run (`requeued`: re-queues made).

    Attributes:
        aborted (int): Aborted.
        failed (int): Failed, or completed out of its limits.
        interrupted (int): Interrupted and not re-queued (policy `report`, or attempts used up).
        passed (int): Completed with a passing verdict.
        queued (int): Queued.
        requeued (int): Re-queues made (attempts beyond the first, over all entries).
        running (int): Running.
        total (int): Entries.
    """

    aborted: int
    failed: int
    interrupted: int
    passed: int
    queued: int
    requeued: int
    running: int
    total: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        aborted = self.aborted

        failed = self.failed

        interrupted = self.interrupted

        passed = self.passed

        queued = self.queued

        requeued = self.requeued

        running = self.running

        total = self.total

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "aborted": aborted,
                "failed": failed,
                "interrupted": interrupted,
                "passed": passed,
                "queued": queued,
                "requeued": requeued,
                "running": running,
                "total": total,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        aborted = d.pop("aborted")

        failed = d.pop("failed")

        interrupted = d.pop("interrupted")

        passed = d.pop("passed")

        queued = d.pop("queued")

        requeued = d.pop("requeued")

        running = d.pop("running")

        total = d.pop("total")

        suite_counts = cls(
            aborted=aborted,
            failed=failed,
            interrupted=interrupted,
            passed=passed,
            queued=queued,
            requeued=requeued,
            running=running,
            total=total,
        )

        suite_counts.additional_properties = d
        return suite_counts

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
