from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.controller import Controller
from ..models.run_request_gains import RunRequestGains
from ..models.run_request_profile import RunRequestProfile
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.fault_request import FaultRequest
    from ..models.run_request_limits import RunRequestLimits
    from ..models.trajectory_request_type_0 import TrajectoryRequestType0
    from ..models.trajectory_request_type_1 import TrajectoryRequestType1
    from ..models.trajectory_request_type_2 import TrajectoryRequestType2
    from ..models.trajectory_request_type_3 import TrajectoryRequestType3
    from ..models.trajectory_request_type_4 import TrajectoryRequestType4


T = TypeVar("T", bound="RunRequest")


@_attrs_define
class RunRequest:
    """`POST /api/v1/runs` body: what to run on the bench.

    Attributes:
        profile (RunRequestProfile): Bench profile name (see `GET /api/v1/profiles`), e.g. `multi-pma-4`. Example:
            multi-pma-4.
        trajectory (TrajectoryRequestType0 | TrajectoryRequestType1 | TrajectoryRequestType2 | TrajectoryRequestType3 |
            TrajectoryRequestType4): A reference trajectory, tagged by `kind`. Angles in degrees, times in seconds.
        bench (None | str | Unset): The bench to run on (`GET /api/v1/benches`). Without it: this
            daemon's bench (SQLite), or the first free bench of the lab serving
            `profile` (PostgreSQL). Example: rig-2.
        controller (Controller | None | Unset):
        faults (list[FaultRequest] | Unset): Faults to inject into a virtual bench (emulator only).
        gains (RunRequestGains | Unset): Gain set of the profile: `simulation` or `experiment` (default: the
            profile's default gain set).
        limits (RunRequestLimits | Unset): Measurement limits by measurement name (see [`MEASUREMENT_NAMES`]);
            they override the profile's and the daemon's defaults.
        load_kg (float | None | Unset): Load mass m2, kilograms (default: the profile's load).
        seed (int | None | Unset): Seed of the plant's sensor noise (emulator only; default 1; at most
            2⁶³ − 1).
        submitted_by (None | str | Unset): Who submits the run (a bench leased by someone else refuses it);
            default `anonymous`. Example: alice.
    """

    profile: RunRequestProfile
    trajectory: (
        TrajectoryRequestType0
        | TrajectoryRequestType1
        | TrajectoryRequestType2
        | TrajectoryRequestType3
        | TrajectoryRequestType4
    )
    bench: None | str | Unset = UNSET
    controller: Controller | None | Unset = UNSET
    faults: list[FaultRequest] | Unset = UNSET
    gains: RunRequestGains | Unset = UNSET
    limits: RunRequestLimits | Unset = UNSET
    load_kg: float | None | Unset = UNSET
    seed: int | None | Unset = UNSET
    submitted_by: None | str | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.trajectory_request_type_0 import TrajectoryRequestType0
        from ..models.trajectory_request_type_1 import TrajectoryRequestType1
        from ..models.trajectory_request_type_2 import TrajectoryRequestType2
        from ..models.trajectory_request_type_3 import TrajectoryRequestType3

        profile = self.profile.value

        trajectory: dict[str, Any]
        if (
            isinstance(self.trajectory, TrajectoryRequestType0)
            or isinstance(self.trajectory, TrajectoryRequestType1)
            or isinstance(self.trajectory, TrajectoryRequestType2)
            or isinstance(self.trajectory, TrajectoryRequestType3)
        ):
            trajectory = self.trajectory.to_dict()
        else:
            trajectory = self.trajectory.to_dict()

        bench: None | str | Unset
        if isinstance(self.bench, Unset):
            bench = UNSET
        else:
            bench = self.bench

        controller: None | str | Unset
        if isinstance(self.controller, Unset):
            controller = UNSET
        elif isinstance(self.controller, Controller):
            controller = self.controller.value
        else:
            controller = self.controller

        faults: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.faults, Unset):
            faults = []
            for faults_item_data in self.faults:
                faults_item = faults_item_data.to_dict()
                faults.append(faults_item)

        gains: str | Unset = UNSET
        if not isinstance(self.gains, Unset):
            gains = self.gains.value

        limits: dict[str, Any] | Unset = UNSET
        if not isinstance(self.limits, Unset):
            limits = self.limits.to_dict()

        load_kg: float | None | Unset
        if isinstance(self.load_kg, Unset):
            load_kg = UNSET
        else:
            load_kg = self.load_kg

        seed: int | None | Unset
        if isinstance(self.seed, Unset):
            seed = UNSET
        else:
            seed = self.seed

        submitted_by: None | str | Unset
        if isinstance(self.submitted_by, Unset):
            submitted_by = UNSET
        else:
            submitted_by = self.submitted_by

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "profile": profile,
                "trajectory": trajectory,
            }
        )
        if bench is not UNSET:
            field_dict["bench"] = bench
        if controller is not UNSET:
            field_dict["controller"] = controller
        if faults is not UNSET:
            field_dict["faults"] = faults
        if gains is not UNSET:
            field_dict["gains"] = gains
        if limits is not UNSET:
            field_dict["limits"] = limits
        if load_kg is not UNSET:
            field_dict["load_kg"] = load_kg
        if seed is not UNSET:
            field_dict["seed"] = seed
        if submitted_by is not UNSET:
            field_dict["submitted_by"] = submitted_by

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.fault_request import FaultRequest
        from ..models.run_request_limits import RunRequestLimits
        from ..models.trajectory_request_type_0 import TrajectoryRequestType0
        from ..models.trajectory_request_type_1 import TrajectoryRequestType1
        from ..models.trajectory_request_type_2 import TrajectoryRequestType2
        from ..models.trajectory_request_type_3 import TrajectoryRequestType3
        from ..models.trajectory_request_type_4 import TrajectoryRequestType4

        d = dict(src_dict)
        profile = RunRequestProfile(d.pop("profile"))

        def _parse_trajectory(
            data: object,
        ) -> (
            TrajectoryRequestType0
            | TrajectoryRequestType1
            | TrajectoryRequestType2
            | TrajectoryRequestType3
            | TrajectoryRequestType4
        ):
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_trajectory_request_type_0 = (
                    TrajectoryRequestType0.from_dict(data)
                )

                return componentsschemas_trajectory_request_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_trajectory_request_type_1 = (
                    TrajectoryRequestType1.from_dict(data)
                )

                return componentsschemas_trajectory_request_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_trajectory_request_type_2 = (
                    TrajectoryRequestType2.from_dict(data)
                )

                return componentsschemas_trajectory_request_type_2
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_trajectory_request_type_3 = (
                    TrajectoryRequestType3.from_dict(data)
                )

                return componentsschemas_trajectory_request_type_3
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_trajectory_request_type_4 = (
                TrajectoryRequestType4.from_dict(data)
            )

            return componentsschemas_trajectory_request_type_4

        trajectory = _parse_trajectory(d.pop("trajectory"))

        def _parse_bench(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        bench = _parse_bench(d.pop("bench", UNSET))

        def _parse_controller(data: object) -> Controller | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                controller_type_1 = Controller(data)

                return controller_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(Controller | None | Unset, data)

        controller = _parse_controller(d.pop("controller", UNSET))

        _faults = d.pop("faults", UNSET)
        faults: list[FaultRequest] | Unset = UNSET
        if _faults is not UNSET:
            faults = []
            for faults_item_data in _faults:
                faults_item = FaultRequest.from_dict(faults_item_data)

                faults.append(faults_item)

        _gains = d.pop("gains", UNSET)
        gains: RunRequestGains | Unset
        if isinstance(_gains, Unset):
            gains = UNSET
        else:
            gains = RunRequestGains(_gains)

        _limits = d.pop("limits", UNSET)
        limits: RunRequestLimits | Unset
        if isinstance(_limits, Unset):
            limits = UNSET
        else:
            limits = RunRequestLimits.from_dict(_limits)

        def _parse_load_kg(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        load_kg = _parse_load_kg(d.pop("load_kg", UNSET))

        def _parse_seed(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        seed = _parse_seed(d.pop("seed", UNSET))

        def _parse_submitted_by(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        submitted_by = _parse_submitted_by(d.pop("submitted_by", UNSET))

        run_request = cls(
            profile=profile,
            trajectory=trajectory,
            bench=bench,
            controller=controller,
            faults=faults,
            gains=gains,
            limits=limits,
            load_kg=load_kg,
            seed=seed,
            submitted_by=submitted_by,
        )

        return run_request
