from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

T = TypeVar("T", bound="SequenceStats")


@_attrs_define
class SequenceStats:
    """What the telemetry sequence numbers say about lost samples, each counter
    one event, judged against the previous sample pushed (the metrics see the
    samples in the order given; the daemon gives them after its
    [`crate::SampleAccounting`], which undoes reordering and drops duplicates).

        Attributes:
            missing_samples (int): Samples missing: the numbers the sample sequence skipped and that
                never came later (the daemon: the accounting's `missing_samples`,
                which also counts the head and tail against the MCU's own count).
            out_of_order_samples (int): Samples whose sequence number is behind the newest by at most twice
                the reorder window (128) and was not seen yet: arrived after a later
                sample. Not duplicates, not resets, not missing.
            sequence_gaps (int): Forward steps of the sample sequence that skipped at least one number
                (a swapped pair makes one, though its skipped sample comes next).
            duplicate_samples (int | Unset): Samples whose sequence number was already seen (sent twice).
            mcu_resets (int | Unset): MCU resets: a sequence number more than twice the reorder window
                (128) behind the newest (the sequence restarts there; SPEC §6.1).
    """

    missing_samples: int
    out_of_order_samples: int
    sequence_gaps: int
    duplicate_samples: int | Unset = UNSET
    mcu_resets: int | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        missing_samples = self.missing_samples

        out_of_order_samples = self.out_of_order_samples

        sequence_gaps = self.sequence_gaps

        duplicate_samples = self.duplicate_samples

        mcu_resets = self.mcu_resets

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "missing_samples": missing_samples,
                "out_of_order_samples": out_of_order_samples,
                "sequence_gaps": sequence_gaps,
            }
        )
        if duplicate_samples is not UNSET:
            field_dict["duplicate_samples"] = duplicate_samples
        if mcu_resets is not UNSET:
            field_dict["mcu_resets"] = mcu_resets

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        missing_samples = d.pop("missing_samples")

        out_of_order_samples = d.pop("out_of_order_samples")

        sequence_gaps = d.pop("sequence_gaps")

        duplicate_samples = d.pop("duplicate_samples", UNSET)

        mcu_resets = d.pop("mcu_resets", UNSET)

        sequence_stats = cls(
            missing_samples=missing_samples,
            out_of_order_samples=out_of_order_samples,
            sequence_gaps=sequence_gaps,
            duplicate_samples=duplicate_samples,
            mcu_resets=mcu_resets,
        )

        sequence_stats.additional_properties = d
        return sequence_stats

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
