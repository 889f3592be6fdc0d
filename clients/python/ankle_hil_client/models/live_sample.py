from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="LiveSample")


@_attrs_define
class LiveSample:
    """A live sample as sent on the event stream.

    Attributes:
        angle_deg (float): Measured angle, degrees.
        desired_deg (float): Desired angle, degrees.
        error_deg (float): Angle error, degrees.
        force_n (float): Force F_A − F_B, newtons.
        mcu_time_us (int): MCU time, µs.
        recruited_a (int): Recruited PMAs, side A.
        recruited_b (int): Recruited PMAs, side B.
        run_id (int): Run the sample belongs to.
        sample_seq (int): Sample sequence.
    """

    angle_deg: float
    desired_deg: float
    error_deg: float
    force_n: float
    mcu_time_us: int
    recruited_a: int
    recruited_b: int
    run_id: int
    sample_seq: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        angle_deg = self.angle_deg

        desired_deg = self.desired_deg

        error_deg = self.error_deg

        force_n = self.force_n

        mcu_time_us = self.mcu_time_us

        recruited_a = self.recruited_a

        recruited_b = self.recruited_b

        run_id = self.run_id

        sample_seq = self.sample_seq

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "angle_deg": angle_deg,
                "desired_deg": desired_deg,
                "error_deg": error_deg,
                "force_n": force_n,
                "mcu_time_us": mcu_time_us,
                "recruited_a": recruited_a,
                "recruited_b": recruited_b,
                "run_id": run_id,
                "sample_seq": sample_seq,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angle_deg = d.pop("angle_deg")

        desired_deg = d.pop("desired_deg")

        error_deg = d.pop("error_deg")

        force_n = d.pop("force_n")

        mcu_time_us = d.pop("mcu_time_us")

        recruited_a = d.pop("recruited_a")

        recruited_b = d.pop("recruited_b")

        run_id = d.pop("run_id")

        sample_seq = d.pop("sample_seq")

        live_sample = cls(
            angle_deg=angle_deg,
            desired_deg=desired_deg,
            error_deg=error_deg,
            force_n=force_n,
            mcu_time_us=mcu_time_us,
            recruited_a=recruited_a,
            recruited_b=recruited_b,
            run_id=run_id,
            sample_seq=sample_seq,
        )

        live_sample.additional_properties = d
        return live_sample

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
