from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.lease import Lease


T = TypeVar("T", bound="BenchRow")


@_attrs_define
class BenchRow:
    """A bench of the lab, as `GET /api/v1/benches` lists it.

    Attributes:
        alive (bool): Whether its heartbeat has not expired.
        api_url (str): Its daemon's API (`--advertise-url`).
        id (str): Bench id (`--bench-id`).
        last_seen (str): Its last heartbeat, RFC 3339.
        link (str): Link state: `connected`, `stale`, `connecting`, `disconnected`.
        profile (str): The profiles it serves, comma-separated (`--bench-profile`).
        state (str): The MCU state it last reported (`Disarmed`, `Running`, …), or
            `unknown` / `stopped`.
        current_run (int | None | Unset): The run on the bench.
        firmware (None | str | Unset): Firmware name and version from its handshake (`null` before one).
        lease (Lease | None | Unset):
    """

    alive: bool
    api_url: str
    id: str
    last_seen: str
    link: str
    profile: str
    state: str
    current_run: int | None | Unset = UNSET
    firmware: None | str | Unset = UNSET
    lease: Lease | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.lease import Lease

        alive = self.alive

        api_url = self.api_url

        id = self.id

        last_seen = self.last_seen

        link = self.link

        profile = self.profile

        state = self.state

        current_run: int | None | Unset
        if isinstance(self.current_run, Unset):
            current_run = UNSET
        else:
            current_run = self.current_run

        firmware: None | str | Unset
        if isinstance(self.firmware, Unset):
            firmware = UNSET
        else:
            firmware = self.firmware

        lease: dict[str, Any] | None | Unset
        if isinstance(self.lease, Unset):
            lease = UNSET
        elif isinstance(self.lease, Lease):
            lease = self.lease.to_dict()
        else:
            lease = self.lease

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "alive": alive,
                "api_url": api_url,
                "id": id,
                "last_seen": last_seen,
                "link": link,
                "profile": profile,
                "state": state,
            }
        )
        if current_run is not UNSET:
            field_dict["current_run"] = current_run
        if firmware is not UNSET:
            field_dict["firmware"] = firmware
        if lease is not UNSET:
            field_dict["lease"] = lease

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.lease import Lease

        d = dict(src_dict)
        alive = d.pop("alive")

        api_url = d.pop("api_url")

        id = d.pop("id")

        last_seen = d.pop("last_seen")

        link = d.pop("link")

        profile = d.pop("profile")

        state = d.pop("state")

        def _parse_current_run(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        current_run = _parse_current_run(d.pop("current_run", UNSET))

        def _parse_firmware(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        firmware = _parse_firmware(d.pop("firmware", UNSET))

        def _parse_lease(data: object) -> Lease | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                lease_type_1 = Lease.from_dict(data)

                return lease_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(Lease | None | Unset, data)

        lease = _parse_lease(d.pop("lease", UNSET))

        bench_row = cls(
            alive=alive,
            api_url=api_url,
            id=id,
            last_seen=last_seen,
            link=link,
            profile=profile,
            state=state,
            current_run=current_run,
            firmware=firmware,
            lease=lease,
        )

        bench_row.additional_properties = d
        return bench_row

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
