from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="ProfileSummary")


@_attrs_define
class ProfileSummary:
    """One line of `GET /api/v1/profiles`.

    Attributes:
        angle_max_deg (float): Highest allowed angle, degrees.
        angle_min_deg (float): Lowest allowed angle, degrees.
        default_gains (str): Gain set used when a run names none.
        description (str): One line for operators.
        load_mass_kg (float): Default load mass, kg.
        mode (str): `s-pma`, `d-pma` or `multi-pma`.
        name (str): Name (file stem), e.g. `multi-pma-4`.
        pmas_per_side (int): PMAs per side.
    """

    angle_max_deg: float
    angle_min_deg: float
    default_gains: str
    description: str
    load_mass_kg: float
    mode: str
    name: str
    pmas_per_side: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        angle_max_deg = self.angle_max_deg

        angle_min_deg = self.angle_min_deg

        default_gains = self.default_gains

        description = self.description

        load_mass_kg = self.load_mass_kg

        mode = self.mode

        name = self.name

        pmas_per_side = self.pmas_per_side

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "angle_max_deg": angle_max_deg,
                "angle_min_deg": angle_min_deg,
                "default_gains": default_gains,
                "description": description,
                "load_mass_kg": load_mass_kg,
                "mode": mode,
                "name": name,
                "pmas_per_side": pmas_per_side,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angle_max_deg = d.pop("angle_max_deg")

        angle_min_deg = d.pop("angle_min_deg")

        default_gains = d.pop("default_gains")

        description = d.pop("description")

        load_mass_kg = d.pop("load_mass_kg")

        mode = d.pop("mode")

        name = d.pop("name")

        pmas_per_side = d.pop("pmas_per_side")

        profile_summary = cls(
            angle_max_deg=angle_max_deg,
            angle_min_deg=angle_min_deg,
            default_gains=default_gains,
            description=description,
            load_mass_kg=load_mass_kg,
            mode=mode,
            name=name,
            pmas_per_side=pmas_per_side,
        )

        profile_summary.additional_properties = d
        return profile_summary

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
