from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.run_state import RunState
from ..models.verdict import Verdict
from ..types import UNSET, Unset

T = TypeVar("T", bound="SuiteEntryView")


@_attrs_define
class SuiteEntryView:
    """One entry of a suite and its current run.

    Attributes:
        attempt (int): Attempt of this run, from 1.
        name (str): Entry name.
        run_id (int): Its current run.
        bench_id (None | str | Unset): The run's bench.
        reason (None | str | Unset): Why it failed, was aborted or interrupted.
        rmse_deg (float | None | Unset): RMSE of the angle, degrees.
        state (None | RunState | Unset):
        verdict (None | Unset | Verdict):
    """

    attempt: int
    name: str
    run_id: int
    bench_id: None | str | Unset = UNSET
    reason: None | str | Unset = UNSET
    rmse_deg: float | None | Unset = UNSET
    state: None | RunState | Unset = UNSET
    verdict: None | Unset | Verdict = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        attempt = self.attempt

        name = self.name

        run_id = self.run_id

        bench_id: None | str | Unset
        if isinstance(self.bench_id, Unset):
            bench_id = UNSET
        else:
            bench_id = self.bench_id

        reason: None | str | Unset
        if isinstance(self.reason, Unset):
            reason = UNSET
        else:
            reason = self.reason

        rmse_deg: float | None | Unset
        if isinstance(self.rmse_deg, Unset):
            rmse_deg = UNSET
        else:
            rmse_deg = self.rmse_deg

        state: None | str | Unset
        if isinstance(self.state, Unset):
            state = UNSET
        elif isinstance(self.state, RunState):
            state = self.state.value
        else:
            state = self.state

        verdict: None | str | Unset
        if isinstance(self.verdict, Unset):
            verdict = UNSET
        elif isinstance(self.verdict, Verdict):
            verdict = self.verdict.value
        else:
            verdict = self.verdict

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "attempt": attempt,
                "name": name,
                "run_id": run_id,
            }
        )
        if bench_id is not UNSET:
            field_dict["bench_id"] = bench_id
        if reason is not UNSET:
            field_dict["reason"] = reason
        if rmse_deg is not UNSET:
            field_dict["rmse_deg"] = rmse_deg
        if state is not UNSET:
            field_dict["state"] = state
        if verdict is not UNSET:
            field_dict["verdict"] = verdict

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        attempt = d.pop("attempt")

        name = d.pop("name")

        run_id = d.pop("run_id")

        def _parse_bench_id(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        bench_id = _parse_bench_id(d.pop("bench_id", UNSET))

        def _parse_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        reason = _parse_reason(d.pop("reason", UNSET))

        def _parse_rmse_deg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        rmse_deg = _parse_rmse_deg(d.pop("rmse_deg", UNSET))

        def _parse_state(data: object) -> None | RunState | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                state_type_1 = RunState(data)

                return state_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | RunState | Unset, data)

        state = _parse_state(d.pop("state", UNSET))

        def _parse_verdict(data: object) -> None | Unset | Verdict:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                verdict_type_1 = Verdict(data)

                return verdict_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Unset | Verdict, data)

        verdict = _parse_verdict(d.pop("verdict", UNSET))

        suite_entry_view = cls(
            attempt=attempt,
            name=name,
            run_id=run_id,
            bench_id=bench_id,
            reason=reason,
            rmse_deg=rmse_deg,
            state=state,
            verdict=verdict,
        )

        suite_entry_view.additional_properties = d
        return suite_entry_view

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
