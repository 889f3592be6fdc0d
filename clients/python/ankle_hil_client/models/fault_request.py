from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.fault_kind_type_0 import FaultKindType0
    from ..models.fault_kind_type_1 import FaultKindType1
    from ..models.fault_kind_type_2 import FaultKindType2
    from ..models.fault_kind_type_3 import FaultKindType3
    from ..models.fault_kind_type_4 import FaultKindType4
    from ..models.fault_kind_type_5 import FaultKindType5
    from ..models.fault_kind_type_6 import FaultKindType6


T = TypeVar("T", bound="FaultRequest")


@_attrs_define
class FaultRequest:
    """A fault injected into a virtual bench.

    Attributes:
        fault (FaultKindType0 | FaultKindType1 | FaultKindType2 | FaultKindType3 | FaultKindType4 | FaultKindType5 |
            FaultKindType6): The faults a virtual bench can inject (mirrors the protocol's `FaultInjection`).
        at_s (float | Unset): Bench time after start at which to inject it, seconds (0 = before start).
    """

    fault: (
        FaultKindType0
        | FaultKindType1
        | FaultKindType2
        | FaultKindType3
        | FaultKindType4
        | FaultKindType5
        | FaultKindType6
    )
    at_s: float | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.fault_kind_type_0 import FaultKindType0
        from ..models.fault_kind_type_1 import FaultKindType1
        from ..models.fault_kind_type_2 import FaultKindType2
        from ..models.fault_kind_type_3 import FaultKindType3
        from ..models.fault_kind_type_4 import FaultKindType4
        from ..models.fault_kind_type_5 import FaultKindType5

        fault: dict[str, Any]
        if (
            isinstance(self.fault, FaultKindType0)
            or isinstance(self.fault, FaultKindType1)
            or isinstance(self.fault, FaultKindType2)
            or isinstance(self.fault, FaultKindType3)
            or isinstance(self.fault, FaultKindType4)
            or isinstance(self.fault, FaultKindType5)
        ):
            fault = self.fault.to_dict()
        else:
            fault = self.fault.to_dict()

        at_s = self.at_s

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "fault": fault,
            }
        )
        if at_s is not UNSET:
            field_dict["at_s"] = at_s

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.fault_kind_type_0 import FaultKindType0
        from ..models.fault_kind_type_1 import FaultKindType1
        from ..models.fault_kind_type_2 import FaultKindType2
        from ..models.fault_kind_type_3 import FaultKindType3
        from ..models.fault_kind_type_4 import FaultKindType4
        from ..models.fault_kind_type_5 import FaultKindType5
        from ..models.fault_kind_type_6 import FaultKindType6

        d = dict(src_dict)

        def _parse_fault(
            data: object,
        ) -> (
            FaultKindType0
            | FaultKindType1
            | FaultKindType2
            | FaultKindType3
            | FaultKindType4
            | FaultKindType5
            | FaultKindType6
        ):
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_0 = FaultKindType0.from_dict(data)

                return componentsschemas_fault_kind_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_1 = FaultKindType1.from_dict(data)

                return componentsschemas_fault_kind_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_2 = FaultKindType2.from_dict(data)

                return componentsschemas_fault_kind_type_2
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_3 = FaultKindType3.from_dict(data)

                return componentsschemas_fault_kind_type_3
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_4 = FaultKindType4.from_dict(data)

                return componentsschemas_fault_kind_type_4
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_fault_kind_type_5 = FaultKindType5.from_dict(data)

                return componentsschemas_fault_kind_type_5
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_fault_kind_type_6 = FaultKindType6.from_dict(data)

            return componentsschemas_fault_kind_type_6

        fault = _parse_fault(d.pop("fault"))

        at_s = d.pop("at_s", UNSET)

        fault_request = cls(
            fault=fault,
            at_s=at_s,
        )

        return fault_request
