from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.run_metrics_view_accounting import RunMetricsViewAccounting


T = TypeVar("T", bound="RunMetricsView")


@_attrs_define
class RunMetricsView:
    """Run metrics: the shared `ankle-analysis` metrics plus link accounting.

    Attributes:
        corrupted_frames (int): Frames that failed their CRC or COBS decoding during the run.
        dropped_frames (int): Samples the MCU produced that never arrived (sequence gaps).
        accounting (RunMetricsViewAccounting | Unset): The accounting of the run's samples by sequence number: frames
            received, distinct samples, duplicates dropped, reordered, late,
            missing (against the MCU's own count too), surplus, rate violations.
        mcu_reported_samples (int | None | Unset): Telemetry samples the MCU says it produced during the run (its
            end-of-run report; `None` when that report did not arrive).
    """

    corrupted_frames: int
    dropped_frames: int
    accounting: RunMetricsViewAccounting | Unset = UNSET
    mcu_reported_samples: int | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        corrupted_frames = self.corrupted_frames

        dropped_frames = self.dropped_frames

        accounting: dict[str, Any] | Unset = UNSET
        if not isinstance(self.accounting, Unset):
            accounting = self.accounting.to_dict()

        mcu_reported_samples: int | None | Unset
        if isinstance(self.mcu_reported_samples, Unset):
            mcu_reported_samples = UNSET
        else:
            mcu_reported_samples = self.mcu_reported_samples

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "corrupted_frames": corrupted_frames,
                "dropped_frames": dropped_frames,
            }
        )
        if accounting is not UNSET:
            field_dict["accounting"] = accounting
        if mcu_reported_samples is not UNSET:
            field_dict["mcu_reported_samples"] = mcu_reported_samples

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.run_metrics_view_accounting import RunMetricsViewAccounting

        d = dict(src_dict)
        corrupted_frames = d.pop("corrupted_frames")

        dropped_frames = d.pop("dropped_frames")

        _accounting = d.pop("accounting", UNSET)
        accounting: RunMetricsViewAccounting | Unset
        if isinstance(_accounting, Unset):
            accounting = UNSET
        else:
            accounting = RunMetricsViewAccounting.from_dict(_accounting)

        def _parse_mcu_reported_samples(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        mcu_reported_samples = _parse_mcu_reported_samples(
            d.pop("mcu_reported_samples", UNSET)
        )

        run_metrics_view = cls(
            corrupted_frames=corrupted_frames,
            dropped_frames=dropped_frames,
            accounting=accounting,
            mcu_reported_samples=mcu_reported_samples,
        )

        run_metrics_view.additional_properties = d
        return run_metrics_view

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
