from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="LinkTotals")


@_attrs_define
class LinkTotals:
    """Counters of the link since the daemon started (all sessions).

    Attributes:
        cobs_errors (int): Frames with invalid COBS.
        crc_errors (int): Frames with a CRC mismatch.
        frames_missing (int): Frames missing according to the envelope sequence.
        other_frame_errors (int): Frames too short, too long, or undecodable.
        protocol_violations (int): Answers to no command of ours, or of another kind than the command gets.
        rx_bytes (int): Bytes received.
        rx_frames (int): Good frames received.
        seq_gaps (int): Places where the MCU's envelope sequence skipped.
        tx_bytes (int): Bytes sent.
        tx_frames (int): Frames sent.
    """

    cobs_errors: int
    crc_errors: int
    frames_missing: int
    other_frame_errors: int
    protocol_violations: int
    rx_bytes: int
    rx_frames: int
    seq_gaps: int
    tx_bytes: int
    tx_frames: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        cobs_errors = self.cobs_errors

        crc_errors = self.crc_errors

        frames_missing = self.frames_missing

        other_frame_errors = self.other_frame_errors

        protocol_violations = self.protocol_violations

        rx_bytes = self.rx_bytes

        rx_frames = self.rx_frames

        seq_gaps = self.seq_gaps

        tx_bytes = self.tx_bytes

        tx_frames = self.tx_frames

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "cobs_errors": cobs_errors,
                "crc_errors": crc_errors,
                "frames_missing": frames_missing,
                "other_frame_errors": other_frame_errors,
                "protocol_violations": protocol_violations,
                "rx_bytes": rx_bytes,
                "rx_frames": rx_frames,
                "seq_gaps": seq_gaps,
                "tx_bytes": tx_bytes,
                "tx_frames": tx_frames,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        cobs_errors = d.pop("cobs_errors")

        crc_errors = d.pop("crc_errors")

        frames_missing = d.pop("frames_missing")

        other_frame_errors = d.pop("other_frame_errors")

        protocol_violations = d.pop("protocol_violations")

        rx_bytes = d.pop("rx_bytes")

        rx_frames = d.pop("rx_frames")

        seq_gaps = d.pop("seq_gaps")

        tx_bytes = d.pop("tx_bytes")

        tx_frames = d.pop("tx_frames")

        link_totals = cls(
            cobs_errors=cobs_errors,
            crc_errors=crc_errors,
            frames_missing=frames_missing,
            other_frame_errors=other_frame_errors,
            protocol_violations=protocol_violations,
            rx_bytes=rx_bytes,
            rx_frames=rx_frames,
            seq_gaps=seq_gaps,
            tx_bytes=tx_bytes,
            tx_frames=tx_frames,
        )

        link_totals.additional_properties = d
        return link_totals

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
