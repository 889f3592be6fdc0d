from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.progress import Progress


T = TypeVar("T", bound="BenchView")


@_attrs_define
class BenchView:
    """What `GET /api/v1/bench` shows of the run manager.

    Attributes:
        estop_latched (bool): E-stop latched.
        queued (list[int]): Queued runs, in order.
        current_run (int | None | Unset): The run on the bench.
        mcu_state (None | str | Unset): Last state the MCU reported (`Disarmed`, `Armed`, `Running`, …).
        mcu_state_reason (None | str | Unset): Reason of the last MCU state change.
        progress (None | Progress | Unset):
    """

    estop_latched: bool
    queued: list[int]
    current_run: int | None | Unset = UNSET
    mcu_state: None | str | Unset = UNSET
    mcu_state_reason: None | str | Unset = UNSET
    progress: None | Progress | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.progress import Progress

        estop_latched = self.estop_latched

        queued = self.queued

        current_run: int | None | Unset
        if isinstance(self.current_run, Unset):
            current_run = UNSET
        else:
            current_run = self.current_run

        mcu_state: None | str | Unset
        if isinstance(self.mcu_state, Unset):
            mcu_state = UNSET
        else:
            mcu_state = self.mcu_state

        mcu_state_reason: None | str | Unset
        if isinstance(self.mcu_state_reason, Unset):
            mcu_state_reason = UNSET
        else:
            mcu_state_reason = self.mcu_state_reason

        progress: dict[str, Any] | None | Unset
        if isinstance(self.progress, Unset):
            progress = UNSET
        elif isinstance(self.progress, Progress):
            progress = self.progress.to_dict()
        else:
            progress = self.progress

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "estop_latched": estop_latched,
                "queued": queued,
            }
        )
        if current_run is not UNSET:
            field_dict["current_run"] = current_run
        if mcu_state is not UNSET:
            field_dict["mcu_state"] = mcu_state
        if mcu_state_reason is not UNSET:
            field_dict["mcu_state_reason"] = mcu_state_reason
        if progress is not UNSET:
            field_dict["progress"] = progress

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.progress import Progress

        d = dict(src_dict)
        estop_latched = d.pop("estop_latched")

        queued = cast(list[int], d.pop("queued"))

        def _parse_current_run(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        current_run = _parse_current_run(d.pop("current_run", UNSET))

        def _parse_mcu_state(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        mcu_state = _parse_mcu_state(d.pop("mcu_state", UNSET))

        def _parse_mcu_state_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        mcu_state_reason = _parse_mcu_state_reason(d.pop("mcu_state_reason", UNSET))

        def _parse_progress(data: object) -> None | Progress | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                progress_type_1 = Progress.from_dict(data)

                return progress_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Progress | Unset, data)

        progress = _parse_progress(d.pop("progress", UNSET))

        bench_view = cls(
            estop_latched=estop_latched,
            queued=queued,
            current_run=current_run,
            mcu_state=mcu_state,
            mcu_state_reason=mcu_state_reason,
            progress=progress,
        )

        bench_view.additional_properties = d
        return bench_view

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
