"""Bytes from the Ellipse's port to logs and ACKs, every rejection counted by its reason.

`SbgStream` puts `logs.decode_log` behind the frame decoder: a valid frame of a log not read
here is counted as `unknown_log`, a log shorter than its minimum as `short_payload`, next to
the frame decoder's rejections (`frame.Rejection`). Nothing rejected is returned.
"""

from __future__ import annotations

from paddy.devices.sbgecom.commands import CMD_0, Ack, CommandId
from paddy.devices.sbgecom.frame import Frame, FrameDecoder, Rejection
from paddy.devices.sbgecom.logs import Log, ShortPayloadError, UnknownLogError, decode_log
from paddy.errors import FrameError

REJECTION_KEYS = (*(r.value for r in Rejection), "short_payload", "unknown_log", "bad_ack")
"""The reasons `SbgStream.counts` reports, in order."""


class SbgStream:
    """Streaming sbgECom decoder: `feed(bytes)` -> the logs and ACKs those bytes completed."""

    def __init__(self) -> None:
        self.frames = FrameDecoder()
        self.logs = 0
        self.acks = 0
        self.short_payload = 0
        self.unknown_log = 0
        self.bad_ack = 0

    def feed(self, data: bytes | bytearray | memoryview) -> list[Log | Ack]:
        return self._decoded(self.frames.feed(data))

    def flush(self) -> list[Log | Ack]:
        """The stream stopped: a partial frame is counted as truncated (`FrameDecoder.flush`)."""
        return self._decoded(self.frames.flush())

    def _decoded(self, frames: list[Frame]) -> list[Log | Ack]:
        out: list[Log | Ack] = []
        for frame in frames:
            if frame.msg_class == CMD_0 and frame.msg_id == CommandId.ACK:
                try:
                    out.append(Ack.decode(frame))
                except FrameError:
                    self.bad_ack += 1
                else:
                    self.acks += 1
                continue
            try:
                out.append(decode_log(frame))
            except ShortPayloadError:
                self.short_payload += 1
            except UnknownLogError:
                self.unknown_log += 1
            else:
                self.logs += 1
        return out

    @property
    def rejected(self) -> int:
        """Frames and logs rejected for any reason."""
        # by key, not over the Counter's values: another thread may be adding to it
        framing = sum(self.frames.rejected[r] for r in Rejection)
        return framing + self.short_payload + self.unknown_log + self.bad_ack

    def counts(self) -> dict[str, int]:
        """Accepted frames and logs, bytes in and skipped, and rejections by reason."""
        counts = {
            "bytes_in": self.frames.bytes_in, "skipped_bytes": self.frames.skipped_bytes,
            "frames_ok": self.frames.frames, "logs_ok": self.logs, "acks": self.acks,
        }
        counts.update({r.value: self.frames.rejected[r] for r in Rejection})
        counts.update(short_payload=self.short_payload, unknown_log=self.unknown_log,
                      bad_ack=self.bad_ack)
        return counts
