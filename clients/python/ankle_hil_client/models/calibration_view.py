from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.calibration_state import CalibrationState
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.calibration_request import CalibrationRequest
    from ..models.calibration_view_progress import CalibrationViewProgress
    from ..models.calibration_view_report import CalibrationViewReport


T = TypeVar("T", bound="CalibrationView")


@_attrs_define
class CalibrationView:
    """A calibration job of a bench and, once done, its result.

    Attributes:
        bench_id (str): The bench.
        created_at (str): When it was asked, RFC 3339.
        id (int): Job id.
        profile (str): The profile of its runs.
        progress (CalibrationViewProgress): Progress while running: `evaluations`, `budget`, `best_cost`.
        report (CalibrationViewReport): The report once done (fitted values with uncertainty, correlations,
            identifiability, residuals before/after, held-out RMSE, replays).
        request (CalibrationRequest): `POST /benches/{id}/calibrations` body.
        state (CalibrationState): Where a calibration job is.
        error (None | str | Unset): Why it failed.
        finished_at (None | str | Unset): When it ended, RFC 3339.
        plant_toml (None | str | Unset): The plant file it made (`--emulate-plant` format).
        version (int | None | Unset): The bench's calibration version it made (once done; 1, 2, …).
    """

    bench_id: str
    created_at: str
    id: int
    profile: str
    progress: CalibrationViewProgress
    report: CalibrationViewReport
    request: CalibrationRequest
    state: CalibrationState
    error: None | str | Unset = UNSET
    finished_at: None | str | Unset = UNSET
    plant_toml: None | str | Unset = UNSET
    version: int | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        bench_id = self.bench_id

        created_at = self.created_at

        id = self.id

        profile = self.profile

        progress = self.progress.to_dict()

        report = self.report.to_dict()

        request = self.request.to_dict()

        state = self.state.value

        error: None | str | Unset
        if isinstance(self.error, Unset):
            error = UNSET
        else:
            error = self.error

        finished_at: None | str | Unset
        if isinstance(self.finished_at, Unset):
            finished_at = UNSET
        else:
            finished_at = self.finished_at

        plant_toml: None | str | Unset
        if isinstance(self.plant_toml, Unset):
            plant_toml = UNSET
        else:
            plant_toml = self.plant_toml

        version: int | None | Unset
        if isinstance(self.version, Unset):
            version = UNSET
        else:
            version = self.version

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "bench_id": bench_id,
                "created_at": created_at,
                "id": id,
                "profile": profile,
                "progress": progress,
                "report": report,
                "request": request,
                "state": state,
            }
        )
        if error is not UNSET:
            field_dict["error"] = error
        if finished_at is not UNSET:
            field_dict["finished_at"] = finished_at
        if plant_toml is not UNSET:
            field_dict["plant_toml"] = plant_toml
        if version is not UNSET:
            field_dict["version"] = version

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.calibration_request import CalibrationRequest
        from ..models.calibration_view_progress import CalibrationViewProgress
        from ..models.calibration_view_report import CalibrationViewReport

        d = dict(src_dict)
        bench_id = d.pop("bench_id")

        created_at = d.pop("created_at")

        id = d.pop("id")

        profile = d.pop("profile")

        progress = CalibrationViewProgress.from_dict(d.pop("progress"))

        report = CalibrationViewReport.from_dict(d.pop("report"))

        request = CalibrationRequest.from_dict(d.pop("request"))

        state = CalibrationState(d.pop("state"))

        def _parse_error(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        error = _parse_error(d.pop("error", UNSET))

        def _parse_finished_at(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        finished_at = _parse_finished_at(d.pop("finished_at", UNSET))

        def _parse_plant_toml(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        plant_toml = _parse_plant_toml(d.pop("plant_toml", UNSET))

        def _parse_version(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        version = _parse_version(d.pop("version", UNSET))

        calibration_view = cls(
            bench_id=bench_id,
            created_at=created_at,
            id=id,
            profile=profile,
            progress=progress,
            report=report,
            request=request,
            state=state,
            error=error,
            finished_at=finished_at,
            plant_toml=plant_toml,
            version=version,
        )

        calibration_view.additional_properties = d
        return calibration_view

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
