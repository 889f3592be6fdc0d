from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.twin_state import TwinState
from ..models.verdict import Verdict
from ..types import UNSET, Unset

T = TypeVar("T", bound="TwinView")


@_attrs_define
class TwinView:
    """A run held against its model (`GET /runs/{id}` → `twin`).

    Attributes:
        params_version (int): The bench's calibration the model used (0: the profile as it is).
        state (TwinState): Where a run's twin check is.
        error (None | str | Unset): Why the replay failed.
        max_angle_rmse_deg (float | None | Unset): The profile's `[twin] max_angle_rmse_deg`, if any.
        outcome (None | Unset | Verdict):
    """

    params_version: int
    state: TwinState
    error: None | str | Unset = UNSET
    max_angle_rmse_deg: float | None | Unset = UNSET
    outcome: None | Unset | Verdict = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        params_version = self.params_version

        state = self.state.value

        error: None | str | Unset
        if isinstance(self.error, Unset):
            error = UNSET
        else:
            error = self.error

        max_angle_rmse_deg: float | None | Unset
        if isinstance(self.max_angle_rmse_deg, Unset):
            max_angle_rmse_deg = UNSET
        else:
            max_angle_rmse_deg = self.max_angle_rmse_deg

        outcome: None | str | Unset
        if isinstance(self.outcome, Unset):
            outcome = UNSET
        elif isinstance(self.outcome, Verdict):
            outcome = self.outcome.value
        else:
            outcome = self.outcome

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "params_version": params_version,
                "state": state,
            }
        )
        if error is not UNSET:
            field_dict["error"] = error
        if max_angle_rmse_deg is not UNSET:
            field_dict["max_angle_rmse_deg"] = max_angle_rmse_deg
        if outcome is not UNSET:
            field_dict["outcome"] = outcome

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        params_version = d.pop("params_version")

        state = TwinState(d.pop("state"))

        def _parse_error(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        error = _parse_error(d.pop("error", UNSET))

        def _parse_max_angle_rmse_deg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        max_angle_rmse_deg = _parse_max_angle_rmse_deg(
            d.pop("max_angle_rmse_deg", UNSET)
        )

        def _parse_outcome(data: object) -> None | Unset | Verdict:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                outcome_type_1 = Verdict(data)

                return outcome_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Unset | Verdict, data)

        outcome = _parse_outcome(d.pop("outcome", UNSET))

        twin_view = cls(
            params_version=params_version,
            state=state,
            error=error,
            max_angle_rmse_deg=max_angle_rmse_deg,
            outcome=outcome,
        )

        twin_view.additional_properties = d
        return twin_view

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
