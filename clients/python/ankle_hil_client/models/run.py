from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.run_state import RunState
from ..models.verdict import Verdict
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.measurement import Measurement
    from ..models.progress import Progress
    from ..models.pruned_file import PrunedFile
    from ..models.run_event_summary import RunEventSummary
    from ..models.run_metrics_view import RunMetricsView
    from ..models.run_request import RunRequest
    from ..models.twin_view import TwinView


T = TypeVar("T", bound="Run")


@_attrs_define
class Run:
    """A run, as `GET /api/v1/runs/{id}` returns it.

    Attributes:
        created_at (str): When it was submitted, RFC 3339.
        event_summary (RunEventSummary): A small summary of a run's event log.
        id (int): Run id.
        measurements (list[Measurement]): Measurements against their limits (once finished).
        request (RunRequest): `POST /api/v1/runs` body: what to run on the bench.
        state (RunState): Life cycle of a run.
        submitted_by (str): Who submitted it.
        bench_id (None | str | Unset): The bench that runs or ran it (`null` while queued for any bench of
            its profile).
        finished_at (None | str | Unset): When it ended, RFC 3339.
        metrics (None | RunMetricsView | Unset):
        progress (None | Progress | Unset):
        pruned (list[PrunedFile] | Unset): Its files retention removed (`--keep-days`, `--keep-gb`): which,
            when, by which rule. Empty while every file is kept.
        reason (None | str | Unset): Why it failed, was aborted or interrupted.
        started_at (None | str | Unset): When it started on the bench, RFC 3339.
        suite_id (int | None | Unset): Its suite, if it is part of one.
        twin (None | TwinView | Unset):
        verdict (None | Unset | Verdict):
    """

    created_at: str
    event_summary: RunEventSummary
    id: int
    measurements: list[Measurement]
    request: RunRequest
    state: RunState
    submitted_by: str
    bench_id: None | str | Unset = UNSET
    finished_at: None | str | Unset = UNSET
    metrics: None | RunMetricsView | Unset = UNSET
    progress: None | Progress | Unset = UNSET
    pruned: list[PrunedFile] | Unset = UNSET
    reason: None | str | Unset = UNSET
    started_at: None | str | Unset = UNSET
    suite_id: int | None | Unset = UNSET
    twin: None | TwinView | Unset = UNSET
    verdict: None | Unset | Verdict = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.progress import Progress
        from ..models.run_metrics_view import RunMetricsView
        from ..models.twin_view import TwinView

        created_at = self.created_at

        event_summary = self.event_summary.to_dict()

        id = self.id

        measurements = []
        for measurements_item_data in self.measurements:
            measurements_item = measurements_item_data.to_dict()
            measurements.append(measurements_item)

        request = self.request.to_dict()

        state = self.state.value

        submitted_by = self.submitted_by

        bench_id: None | str | Unset
        if isinstance(self.bench_id, Unset):
            bench_id = UNSET
        else:
            bench_id = self.bench_id

        finished_at: None | str | Unset
        if isinstance(self.finished_at, Unset):
            finished_at = UNSET
        else:
            finished_at = self.finished_at

        metrics: dict[str, Any] | None | Unset
        if isinstance(self.metrics, Unset):
            metrics = UNSET
        elif isinstance(self.metrics, RunMetricsView):
            metrics = self.metrics.to_dict()
        else:
            metrics = self.metrics

        progress: dict[str, Any] | None | Unset
        if isinstance(self.progress, Unset):
            progress = UNSET
        elif isinstance(self.progress, Progress):
            progress = self.progress.to_dict()
        else:
            progress = self.progress

        pruned: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.pruned, Unset):
            pruned = []
            for pruned_item_data in self.pruned:
                pruned_item = pruned_item_data.to_dict()
                pruned.append(pruned_item)

        reason: None | str | Unset
        if isinstance(self.reason, Unset):
            reason = UNSET
        else:
            reason = self.reason

        started_at: None | str | Unset
        if isinstance(self.started_at, Unset):
            started_at = UNSET
        else:
            started_at = self.started_at

        suite_id: int | None | Unset
        if isinstance(self.suite_id, Unset):
            suite_id = UNSET
        else:
            suite_id = self.suite_id

        twin: dict[str, Any] | None | Unset
        if isinstance(self.twin, Unset):
            twin = UNSET
        elif isinstance(self.twin, TwinView):
            twin = self.twin.to_dict()
        else:
            twin = self.twin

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
                "created_at": created_at,
                "event_summary": event_summary,
                "id": id,
                "measurements": measurements,
                "request": request,
                "state": state,
                "submitted_by": submitted_by,
            }
        )
        if bench_id is not UNSET:
            field_dict["bench_id"] = bench_id
        if finished_at is not UNSET:
            field_dict["finished_at"] = finished_at
        if metrics is not UNSET:
            field_dict["metrics"] = metrics
        if progress is not UNSET:
            field_dict["progress"] = progress
        if pruned is not UNSET:
            field_dict["pruned"] = pruned
        if reason is not UNSET:
            field_dict["reason"] = reason
        if started_at is not UNSET:
            field_dict["started_at"] = started_at
        if suite_id is not UNSET:
            field_dict["suite_id"] = suite_id
        if twin is not UNSET:
            field_dict["twin"] = twin
        if verdict is not UNSET:
            field_dict["verdict"] = verdict

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.measurement import Measurement
        from ..models.progress import Progress
        from ..models.pruned_file import PrunedFile
        from ..models.run_event_summary import RunEventSummary
        from ..models.run_metrics_view import RunMetricsView
        from ..models.run_request import RunRequest
        from ..models.twin_view import TwinView

        d = dict(src_dict)
        created_at = d.pop("created_at")

        event_summary = RunEventSummary.from_dict(d.pop("event_summary"))

        id = d.pop("id")

        measurements = []
        _measurements = d.pop("measurements")
        for measurements_item_data in _measurements:
            measurements_item = Measurement.from_dict(measurements_item_data)

            measurements.append(measurements_item)

        request = RunRequest.from_dict(d.pop("request"))

        state = RunState(d.pop("state"))

        submitted_by = d.pop("submitted_by")

        def _parse_bench_id(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        bench_id = _parse_bench_id(d.pop("bench_id", UNSET))

        def _parse_finished_at(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        finished_at = _parse_finished_at(d.pop("finished_at", UNSET))

        def _parse_metrics(data: object) -> None | RunMetricsView | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                metrics_type_1 = RunMetricsView.from_dict(data)

                return metrics_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | RunMetricsView | Unset, data)

        metrics = _parse_metrics(d.pop("metrics", UNSET))

        def _parse_progress(data: object) -> None | Progress | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                progress_type_1 = Progress.from_dict(data)

                return progress_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Progress | Unset, data)

        progress = _parse_progress(d.pop("progress", UNSET))

        _pruned = d.pop("pruned", UNSET)
        pruned: list[PrunedFile] | Unset = UNSET
        if _pruned is not UNSET:
            pruned = []
            for pruned_item_data in _pruned:
                pruned_item = PrunedFile.from_dict(pruned_item_data)

                pruned.append(pruned_item)

        def _parse_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        reason = _parse_reason(d.pop("reason", UNSET))

        def _parse_started_at(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        started_at = _parse_started_at(d.pop("started_at", UNSET))

        def _parse_suite_id(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        suite_id = _parse_suite_id(d.pop("suite_id", UNSET))

        def _parse_twin(data: object) -> None | TwinView | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                twin_type_1 = TwinView.from_dict(data)

                return twin_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | TwinView | Unset, data)

        twin = _parse_twin(d.pop("twin", UNSET))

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

        run = cls(
            created_at=created_at,
            event_summary=event_summary,
            id=id,
            measurements=measurements,
            request=request,
            state=state,
            submitted_by=submitted_by,
            bench_id=bench_id,
            finished_at=finished_at,
            metrics=metrics,
            progress=progress,
            pruned=pruned,
            reason=reason,
            started_at=started_at,
            suite_id=suite_id,
            twin=twin,
            verdict=verdict,
        )

        run.additional_properties = d
        return run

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
