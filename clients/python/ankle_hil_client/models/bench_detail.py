from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.bench_row import BenchRow
    from ..models.calibration_view import CalibrationView


T = TypeVar("T", bound="BenchDetail")


@_attrs_define
class BenchDetail:
    """A bench with the calibration of its model in force.

    Attributes:
        bench (BenchRow): A bench of the lab, as `GET /api/v1/benches` lists it.
        calibration (CalibrationView | None | Unset):
    """

    bench: BenchRow
    calibration: CalibrationView | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.calibration_view import CalibrationView

        bench = self.bench.to_dict()

        calibration: dict[str, Any] | None | Unset
        if isinstance(self.calibration, Unset):
            calibration = UNSET
        elif isinstance(self.calibration, CalibrationView):
            calibration = self.calibration.to_dict()
        else:
            calibration = self.calibration

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "bench": bench,
            }
        )
        if calibration is not UNSET:
            field_dict["calibration"] = calibration

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.bench_row import BenchRow
        from ..models.calibration_view import CalibrationView

        d = dict(src_dict)
        bench = BenchRow.from_dict(d.pop("bench"))

        def _parse_calibration(data: object) -> CalibrationView | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                calibration_type_1 = CalibrationView.from_dict(data)

                return calibration_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(CalibrationView | None | Unset, data)

        calibration = _parse_calibration(d.pop("calibration", UNSET))

        bench_detail = cls(
            bench=bench,
            calibration=calibration,
        )

        bench_detail.additional_properties = d
        return bench_detail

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
