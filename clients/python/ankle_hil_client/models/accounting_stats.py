from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

T = TypeVar("T", bound="AccountingStats")


@_attrs_define
class AccountingStats:
    """The accounting of a run's samples.

    Attributes:
        duplicate_samples (int): Frames dropped because their `sample_seq` had been taken already (a
            sample sent or delivered twice). A duplicate is never counted as
            reordered, late or missing.
        late_samples (int): Frames that arrived after their gap had been given up as missing
            (more than the reorder window, 64 samples, late); dropped, and their
            sample stays counted in `missing_samples`.
        missing_samples (int): Samples never handed on: `sample_seq` numbers skipped within the
            run, or the shortfall against the MCU's own count
            (`RunFinished.samples`) when that is larger (it also sees the head
            and the tail).
        rate_violations (int): Samples handed on less than half a telemetry period (MCU time) after
            the previous one: telemetry faster than configured.
        received_frames (int): Telemetry frames of the run that reached the accounting (decoded,
            flagged `RUNNING`), before any was dropped.
        reordered_samples (int): Samples that arrived after a sample with a later `sample_seq` and
            were put back in order (a swapped pair counts one). Not missing, not
            dropped.
        samples (int): Distinct samples handed on to the record (metrics, CSV, live
            stream), each once, in `sample_seq` order.
        surplus_samples (int): Samples handed on beyond the MCU's own count.
        device_samples (int | None | Unset): The MCU's own count of the run's samples (`RunFinished.samples`),
            when it came.
        mcu_resets (int | Unset): MCU resets seen in the samples: a `sample_seq` more than twice the
            reorder window (128 samples) behind the newest, or an MCU time before
            the newest sample's on a later `sample_seq` (each reset counts one,
            however far back; the sequence starts again there).
    """

    duplicate_samples: int
    late_samples: int
    missing_samples: int
    rate_violations: int
    received_frames: int
    reordered_samples: int
    samples: int
    surplus_samples: int
    device_samples: int | None | Unset = UNSET
    mcu_resets: int | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        duplicate_samples = self.duplicate_samples

        late_samples = self.late_samples

        missing_samples = self.missing_samples

        rate_violations = self.rate_violations

        received_frames = self.received_frames

        reordered_samples = self.reordered_samples

        samples = self.samples

        surplus_samples = self.surplus_samples

        device_samples: int | None | Unset
        if isinstance(self.device_samples, Unset):
            device_samples = UNSET
        else:
            device_samples = self.device_samples

        mcu_resets = self.mcu_resets

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "duplicate_samples": duplicate_samples,
                "late_samples": late_samples,
                "missing_samples": missing_samples,
                "rate_violations": rate_violations,
                "received_frames": received_frames,
                "reordered_samples": reordered_samples,
                "samples": samples,
                "surplus_samples": surplus_samples,
            }
        )
        if device_samples is not UNSET:
            field_dict["device_samples"] = device_samples
        if mcu_resets is not UNSET:
            field_dict["mcu_resets"] = mcu_resets

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        duplicate_samples = d.pop("duplicate_samples")

        late_samples = d.pop("late_samples")

        missing_samples = d.pop("missing_samples")

        rate_violations = d.pop("rate_violations")

        received_frames = d.pop("received_frames")

        reordered_samples = d.pop("reordered_samples")

        samples = d.pop("samples")

        surplus_samples = d.pop("surplus_samples")

        def _parse_device_samples(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        device_samples = _parse_device_samples(d.pop("device_samples", UNSET))

        mcu_resets = d.pop("mcu_resets", UNSET)

        accounting_stats = cls(
            duplicate_samples=duplicate_samples,
            late_samples=late_samples,
            missing_samples=missing_samples,
            rate_violations=rate_violations,
            received_frames=received_frames,
            reordered_samples=reordered_samples,
            samples=samples,
            surplus_samples=surplus_samples,
            device_samples=device_samples,
            mcu_resets=mcu_resets,
        )

        accounting_stats.additional_properties = d
        return accounting_stats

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
