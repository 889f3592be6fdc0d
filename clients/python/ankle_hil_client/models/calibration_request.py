from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="CalibrationRequest")


@_attrs_define
class CalibrationRequest:
    """`POST /benches/{id}/calibrations` body.

    Attributes:
        params (list[str]): Parameters to fit (`ankle-emulator calibrate --list-params`):
            `KEY` or `KEY=MIN:MAX` (1..=11).
        runs (list[int]): Recorded runs of this bench to fit (1..=16, all of one profile, each
            with samples).
        held_out (int | None | Unset): A run to report the RMSE on, not fitted.
    """

    params: list[str]
    runs: list[int]
    held_out: int | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        params = self.params

        runs = self.runs

        held_out: int | None | Unset
        if isinstance(self.held_out, Unset):
            held_out = UNSET
        else:
            held_out = self.held_out

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "params": params,
                "runs": runs,
            }
        )
        if held_out is not UNSET:
            field_dict["held_out"] = held_out

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        params = cast(list[str], d.pop("params"))

        runs = cast(list[int], d.pop("runs"))

        def _parse_held_out(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        held_out = _parse_held_out(d.pop("held_out", UNSET))

        calibration_request = cls(
            params=params,
            runs=runs,
            held_out=held_out,
        )

        return calibration_request
