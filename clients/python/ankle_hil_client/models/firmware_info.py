from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="FirmwareInfo")


@_attrs_define
class FirmwareInfo:
    """What the MCU said about itself in its `HelloReply`.

    Attributes:
        control_period_us (int): Control period, µs.
        encoder_counts_per_rev (int): Encoder counts per revolution.
        is_virtual (bool): `true` for the virtual MCU (accepts emulator commands).
        max_telemetry_hz (int): Highest telemetry rate, Hz.
        max_trajectory_points (int): Most points of a point table.
        name (str): Firmware name.
        pmas_per_side_max (int): Most PMAs per side.
        protocol_version (int): Protocol version.
        schema_fingerprint (str): Schema fingerprint, hex.
        version (str): Firmware version.
    """

    control_period_us: int
    encoder_counts_per_rev: int
    is_virtual: bool
    max_telemetry_hz: int
    max_trajectory_points: int
    name: str
    pmas_per_side_max: int
    protocol_version: int
    schema_fingerprint: str
    version: str
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        control_period_us = self.control_period_us

        encoder_counts_per_rev = self.encoder_counts_per_rev

        is_virtual = self.is_virtual

        max_telemetry_hz = self.max_telemetry_hz

        max_trajectory_points = self.max_trajectory_points

        name = self.name

        pmas_per_side_max = self.pmas_per_side_max

        protocol_version = self.protocol_version

        schema_fingerprint = self.schema_fingerprint

        version = self.version

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "control_period_us": control_period_us,
                "encoder_counts_per_rev": encoder_counts_per_rev,
                "is_virtual": is_virtual,
                "max_telemetry_hz": max_telemetry_hz,
                "max_trajectory_points": max_trajectory_points,
                "name": name,
                "pmas_per_side_max": pmas_per_side_max,
                "protocol_version": protocol_version,
                "schema_fingerprint": schema_fingerprint,
                "version": version,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        control_period_us = d.pop("control_period_us")

        encoder_counts_per_rev = d.pop("encoder_counts_per_rev")

        is_virtual = d.pop("is_virtual")

        max_telemetry_hz = d.pop("max_telemetry_hz")

        max_trajectory_points = d.pop("max_trajectory_points")

        name = d.pop("name")

        pmas_per_side_max = d.pop("pmas_per_side_max")

        protocol_version = d.pop("protocol_version")

        schema_fingerprint = d.pop("schema_fingerprint")

        version = d.pop("version")

        firmware_info = cls(
            control_period_us=control_period_us,
            encoder_counts_per_rev=encoder_counts_per_rev,
            is_virtual=is_virtual,
            max_telemetry_hz=max_telemetry_hz,
            max_trajectory_points=max_trajectory_points,
            name=name,
            pmas_per_side_max=pmas_per_side_max,
            protocol_version=protocol_version,
            schema_fingerprint=schema_fingerprint,
            version=version,
        )

        firmware_info.additional_properties = d
        return firmware_info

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
