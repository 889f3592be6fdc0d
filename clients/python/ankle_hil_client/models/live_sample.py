from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

T = TypeVar("T", bound="LiveSample")


@_attrs_define
class LiveSample:
    """A live sample as sent on the event stream: the run's id and the
    sample's [`SampleRow`] (the row of the run's samples CSV), flattened.

        Attributes:
            angle_deg (float): Measured angle θ (from the encoder), degrees.
            desired_deg (float): Desired angle θd, degrees.
            duty_a_permille (int): PWM duty of side A, per mille.
            duty_b_permille (int): PWM duty of side B, per mille.
            error_deg (float): Angle error e = θd − θ, degrees.
            flags (int): State flags (`ankle_protocol::StateFlags` bits).
            force_n (float): Force transducer F_A − F_B, newtons.
            mcu_time_us (int): MCU clock at the sample, µs since the MCU started.
            pressure_a_kpa (int): Pressure of side A's recruited PMAs, kPa gauge.
            pressure_b_kpa (int): Pressure of side B's recruited PMAs, kPa gauge.
            recruited_a (int): PMAs recruited on side A, n_A.
            recruited_b (int): PMAs recruited on side B, n_B.
            sample_seq (int): Telemetry sample sequence number.
            valve_mask (int): Valve states: bit i = PMA i of side A open, bit 4 + i = PMA i of side B.
            run_id (int): Run the sample belongs to.
            host_rx_us (int | None | Unset): Host receive time, µs since the run started on the host (the daemon
                only; empty offline).
            max_force_a_n (float | None | Unset): Plant truth: most force side A's recruited PMAs could give at supply
                pressure, n · F(ε, p_supply) (eq 13, 16, 17; Fig. 8–10), N.
            max_force_b_n (float | None | Unset): Plant truth: the same for side B, N.
            tendon_force_a_n (float | None | Unset): Plant truth (an emulator only): tendon force of side A, the sum over
                its recruited PMAs (eq 13, 16), N.
            tendon_force_b_n (float | None | Unset): Plant truth: tendon force of side B, N.
    """

    angle_deg: float
    desired_deg: float
    duty_a_permille: int
    duty_b_permille: int
    error_deg: float
    flags: int
    force_n: float
    mcu_time_us: int
    pressure_a_kpa: int
    pressure_b_kpa: int
    recruited_a: int
    recruited_b: int
    sample_seq: int
    valve_mask: int
    run_id: int
    host_rx_us: int | None | Unset = UNSET
    max_force_a_n: float | None | Unset = UNSET
    max_force_b_n: float | None | Unset = UNSET
    tendon_force_a_n: float | None | Unset = UNSET
    tendon_force_b_n: float | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        angle_deg = self.angle_deg

        desired_deg = self.desired_deg

        duty_a_permille = self.duty_a_permille

        duty_b_permille = self.duty_b_permille

        error_deg = self.error_deg

        flags = self.flags

        force_n = self.force_n

        mcu_time_us = self.mcu_time_us

        pressure_a_kpa = self.pressure_a_kpa

        pressure_b_kpa = self.pressure_b_kpa

        recruited_a = self.recruited_a

        recruited_b = self.recruited_b

        sample_seq = self.sample_seq

        valve_mask = self.valve_mask

        run_id = self.run_id

        host_rx_us: int | None | Unset
        if isinstance(self.host_rx_us, Unset):
            host_rx_us = UNSET
        else:
            host_rx_us = self.host_rx_us

        max_force_a_n: float | None | Unset
        if isinstance(self.max_force_a_n, Unset):
            max_force_a_n = UNSET
        else:
            max_force_a_n = self.max_force_a_n

        max_force_b_n: float | None | Unset
        if isinstance(self.max_force_b_n, Unset):
            max_force_b_n = UNSET
        else:
            max_force_b_n = self.max_force_b_n

        tendon_force_a_n: float | None | Unset
        if isinstance(self.tendon_force_a_n, Unset):
            tendon_force_a_n = UNSET
        else:
            tendon_force_a_n = self.tendon_force_a_n

        tendon_force_b_n: float | None | Unset
        if isinstance(self.tendon_force_b_n, Unset):
            tendon_force_b_n = UNSET
        else:
            tendon_force_b_n = self.tendon_force_b_n

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "angle_deg": angle_deg,
                "desired_deg": desired_deg,
                "duty_a_permille": duty_a_permille,
                "duty_b_permille": duty_b_permille,
                "error_deg": error_deg,
                "flags": flags,
                "force_n": force_n,
                "mcu_time_us": mcu_time_us,
                "pressure_a_kpa": pressure_a_kpa,
                "pressure_b_kpa": pressure_b_kpa,
                "recruited_a": recruited_a,
                "recruited_b": recruited_b,
                "sample_seq": sample_seq,
                "valve_mask": valve_mask,
                "run_id": run_id,
            }
        )
        if host_rx_us is not UNSET:
            field_dict["host_rx_us"] = host_rx_us
        if max_force_a_n is not UNSET:
            field_dict["max_force_a_n"] = max_force_a_n
        if max_force_b_n is not UNSET:
            field_dict["max_force_b_n"] = max_force_b_n
        if tendon_force_a_n is not UNSET:
            field_dict["tendon_force_a_n"] = tendon_force_a_n
        if tendon_force_b_n is not UNSET:
            field_dict["tendon_force_b_n"] = tendon_force_b_n

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angle_deg = d.pop("angle_deg")

        desired_deg = d.pop("desired_deg")

        duty_a_permille = d.pop("duty_a_permille")

        duty_b_permille = d.pop("duty_b_permille")

        error_deg = d.pop("error_deg")

        flags = d.pop("flags")

        force_n = d.pop("force_n")

        mcu_time_us = d.pop("mcu_time_us")

        pressure_a_kpa = d.pop("pressure_a_kpa")

        pressure_b_kpa = d.pop("pressure_b_kpa")

        recruited_a = d.pop("recruited_a")

        recruited_b = d.pop("recruited_b")

        sample_seq = d.pop("sample_seq")

        valve_mask = d.pop("valve_mask")

        run_id = d.pop("run_id")

        def _parse_host_rx_us(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        host_rx_us = _parse_host_rx_us(d.pop("host_rx_us", UNSET))

        def _parse_max_force_a_n(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        max_force_a_n = _parse_max_force_a_n(d.pop("max_force_a_n", UNSET))

        def _parse_max_force_b_n(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        max_force_b_n = _parse_max_force_b_n(d.pop("max_force_b_n", UNSET))

        def _parse_tendon_force_a_n(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        tendon_force_a_n = _parse_tendon_force_a_n(d.pop("tendon_force_a_n", UNSET))

        def _parse_tendon_force_b_n(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        tendon_force_b_n = _parse_tendon_force_b_n(d.pop("tendon_force_b_n", UNSET))

        live_sample = cls(
            angle_deg=angle_deg,
            desired_deg=desired_deg,
            duty_a_permille=duty_a_permille,
            duty_b_permille=duty_b_permille,
            error_deg=error_deg,
            flags=flags,
            force_n=force_n,
            mcu_time_us=mcu_time_us,
            pressure_a_kpa=pressure_a_kpa,
            pressure_b_kpa=pressure_b_kpa,
            recruited_a=recruited_a,
            recruited_b=recruited_b,
            sample_seq=sample_seq,
            valve_mask=valve_mask,
            run_id=run_id,
            host_rx_us=host_rx_us,
            max_force_a_n=max_force_a_n,
            max_force_b_n=max_force_b_n,
            tendon_force_a_n=tendon_force_a_n,
            tendon_force_b_n=tendon_force_b_n,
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
