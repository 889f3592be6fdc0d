from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.measurement_limit import MeasurementLimit


T = TypeVar("T", bound="RunRequestLimits")


@_attrs_define
class RunRequestLimits:
    """Measurement limits by measurement name (see [`MEASUREMENT_NAMES`]);
    they override the profile's and the daemon's defaults.

    """

    additional_properties: dict[str, MeasurementLimit] = _attrs_field(
        init=False, factory=dict
    )

    def to_dict(self) -> dict[str, Any]:

        field_dict: dict[str, Any] = {}
        for prop_name, prop in self.additional_properties.items():
            field_dict[prop_name] = prop.to_dict()

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.measurement_limit import MeasurementLimit

        d = dict(src_dict)
        run_request_limits = cls()

        additional_properties = {}
        for prop_name, prop_dict in d.items():
            additional_property = MeasurementLimit.from_dict(prop_dict)

            additional_properties[prop_name] = additional_property

        run_request_limits.additional_properties = additional_properties
        return run_request_limits

    @property
    def additional_keys(self) -> list[str]:
        return list(self.additional_properties.keys())

    def __getitem__(self, key: str) -> MeasurementLimit:
        return self.additional_properties[key]

    def __setitem__(self, key: str, value: MeasurementLimit) -> None:
        self.additional_properties[key] = value

    def __delitem__(self, key: str) -> None:
        del self.additional_properties[key]

    def __contains__(self, key: str) -> bool:
        return key in self.additional_properties
