from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.recruitment_histogram import RecruitmentHistogram
    from ..models.recruitment_segment import RecruitmentSegment
    from ..models.sequence_stats import SequenceStats
    from ..models.stall_criteria import StallCriteria


T = TypeVar("T", bound="RunMetrics")


@_attrs_define
class RunMetrics:
    """Metrics of one run, computed from its telemetry samples in arrival order.

    Error e = θd − θ (desired minus measured), degrees. Times are relative to
    the first sample's MCU time. The error statistics are `None` for a run
    without samples.

        Attributes:
            duration_s (float): MCU time from the first to the last sample, s.
            recruitment_histogram (RecruitmentHistogram): Samples per recruited count, per side: `side_a[n]` = number of
                samples
                with n_A = n (n = 0..=4; index 4 also holds any larger count).
            recruitment_timeline (list[RecruitmentSegment]): Intervals of constant (n_A, n_B).
            samples (int): Samples received.
            sequence (SequenceStats): What the telemetry sequence numbers say about lost samples, each counter
                one event, judged against the previous sample pushed (the metrics see the
                samples in the order given; the daemon gives them after its
                [`crate::SampleAccounting`], which undoes reordering and drops duplicates).
            stall_criteria (StallCriteria): Thresholds of the stall rule (module docs). Reported beside the result so
                a stall figure is never read without its definition.
            stall_intervals_s (list[list[float]]): Stall intervals `[start_s, end_s]` (see [`crate::stall`]).
            stall_time_s (float): Total time in stalls, s.
            air_g (float | None | Unset): Air drawn from the supply over the run, g (emulator only: from its
                plant report; `None` when not known).
            err_max_deg (float | None | Unset): Largest angle error, degrees.
            err_min_deg (float | None | Unset): Smallest (most negative) angle error, degrees (Fig. 15 ranges).
            rmse_deg (float | None | Unset): Root mean square of the angle error, degrees (the paper's Table 3).
            valve_switchings (int | None | Unset): Valve switchings (each valve open↔closed counts one) over the run
                (emulator only: from its plant report; `None` when not known).
            valve_switchings_per_s (float | None | Unset): `valve_switchings` per second of run (`duration_s`), 1/s.
    """

    duration_s: float
    recruitment_histogram: RecruitmentHistogram
    recruitment_timeline: list[RecruitmentSegment]
    samples: int
    sequence: SequenceStats
    stall_criteria: StallCriteria
    stall_intervals_s: list[list[float]]
    stall_time_s: float
    air_g: float | None | Unset = UNSET
    err_max_deg: float | None | Unset = UNSET
    err_min_deg: float | None | Unset = UNSET
    rmse_deg: float | None | Unset = UNSET
    valve_switchings: int | None | Unset = UNSET
    valve_switchings_per_s: float | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        duration_s = self.duration_s

        recruitment_histogram = self.recruitment_histogram.to_dict()

        recruitment_timeline = []
        for recruitment_timeline_item_data in self.recruitment_timeline:
            recruitment_timeline_item = recruitment_timeline_item_data.to_dict()
            recruitment_timeline.append(recruitment_timeline_item)

        samples = self.samples

        sequence = self.sequence.to_dict()

        stall_criteria = self.stall_criteria.to_dict()

        stall_intervals_s = []
        for stall_intervals_s_item_data in self.stall_intervals_s:
            stall_intervals_s_item = stall_intervals_s_item_data

            stall_intervals_s.append(stall_intervals_s_item)

        stall_time_s = self.stall_time_s

        air_g: float | None | Unset
        if isinstance(self.air_g, Unset):
            air_g = UNSET
        else:
            air_g = self.air_g

        err_max_deg: float | None | Unset
        if isinstance(self.err_max_deg, Unset):
            err_max_deg = UNSET
        else:
            err_max_deg = self.err_max_deg

        err_min_deg: float | None | Unset
        if isinstance(self.err_min_deg, Unset):
            err_min_deg = UNSET
        else:
            err_min_deg = self.err_min_deg

        rmse_deg: float | None | Unset
        if isinstance(self.rmse_deg, Unset):
            rmse_deg = UNSET
        else:
            rmse_deg = self.rmse_deg

        valve_switchings: int | None | Unset
        if isinstance(self.valve_switchings, Unset):
            valve_switchings = UNSET
        else:
            valve_switchings = self.valve_switchings

        valve_switchings_per_s: float | None | Unset
        if isinstance(self.valve_switchings_per_s, Unset):
            valve_switchings_per_s = UNSET
        else:
            valve_switchings_per_s = self.valve_switchings_per_s

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "duration_s": duration_s,
                "recruitment_histogram": recruitment_histogram,
                "recruitment_timeline": recruitment_timeline,
                "samples": samples,
                "sequence": sequence,
                "stall_criteria": stall_criteria,
                "stall_intervals_s": stall_intervals_s,
                "stall_time_s": stall_time_s,
            }
        )
        if air_g is not UNSET:
            field_dict["air_g"] = air_g
        if err_max_deg is not UNSET:
            field_dict["err_max_deg"] = err_max_deg
        if err_min_deg is not UNSET:
            field_dict["err_min_deg"] = err_min_deg
        if rmse_deg is not UNSET:
            field_dict["rmse_deg"] = rmse_deg
        if valve_switchings is not UNSET:
            field_dict["valve_switchings"] = valve_switchings
        if valve_switchings_per_s is not UNSET:
            field_dict["valve_switchings_per_s"] = valve_switchings_per_s

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.recruitment_histogram import RecruitmentHistogram
        from ..models.recruitment_segment import RecruitmentSegment
        from ..models.sequence_stats import SequenceStats
        from ..models.stall_criteria import StallCriteria

        d = dict(src_dict)
        duration_s = d.pop("duration_s")

        recruitment_histogram = RecruitmentHistogram.from_dict(
            d.pop("recruitment_histogram")
        )

        recruitment_timeline = []
        _recruitment_timeline = d.pop("recruitment_timeline")
        for recruitment_timeline_item_data in _recruitment_timeline:
            recruitment_timeline_item = RecruitmentSegment.from_dict(
                recruitment_timeline_item_data
            )

            recruitment_timeline.append(recruitment_timeline_item)

        samples = d.pop("samples")

        sequence = SequenceStats.from_dict(d.pop("sequence"))

        stall_criteria = StallCriteria.from_dict(d.pop("stall_criteria"))

        stall_intervals_s = []
        _stall_intervals_s = d.pop("stall_intervals_s")
        for stall_intervals_s_item_data in _stall_intervals_s:
            stall_intervals_s_item = cast(list[float], stall_intervals_s_item_data)

            stall_intervals_s.append(stall_intervals_s_item)

        stall_time_s = d.pop("stall_time_s")

        def _parse_air_g(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        air_g = _parse_air_g(d.pop("air_g", UNSET))

        def _parse_err_max_deg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        err_max_deg = _parse_err_max_deg(d.pop("err_max_deg", UNSET))

        def _parse_err_min_deg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        err_min_deg = _parse_err_min_deg(d.pop("err_min_deg", UNSET))

        def _parse_rmse_deg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        rmse_deg = _parse_rmse_deg(d.pop("rmse_deg", UNSET))

        def _parse_valve_switchings(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        valve_switchings = _parse_valve_switchings(d.pop("valve_switchings", UNSET))

        def _parse_valve_switchings_per_s(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        valve_switchings_per_s = _parse_valve_switchings_per_s(
            d.pop("valve_switchings_per_s", UNSET)
        )

        run_metrics = cls(
            duration_s=duration_s,
            recruitment_histogram=recruitment_histogram,
            recruitment_timeline=recruitment_timeline,
            samples=samples,
            sequence=sequence,
            stall_criteria=stall_criteria,
            stall_intervals_s=stall_intervals_s,
            stall_time_s=stall_time_s,
            air_g=air_g,
            err_max_deg=err_max_deg,
            err_min_deg=err_min_deg,
            rmse_deg=rmse_deg,
            valve_switchings=valve_switchings,
            valve_switchings_per_s=valve_switchings_per_s,
        )

        run_metrics.additional_properties = d
        return run_metrics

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
