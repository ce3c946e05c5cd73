"""sbgECom configuration commands (DEVICES.md sec. 2.5): OUTPUT_CONF and its ACK."""

from __future__ import annotations

import pytest

from paddy.devices.sbgecom.commands import CMD_0, Ack, OutputConf, OutputPort, OutputRate
from paddy.devices.sbgecom.frame import Frame
from paddy.devices.sbgecom.logs import LOG_ECOM_0, LogId
from paddy.errors import FrameError


def test_output_conf_carries_port_log_class_and_rate_code():
    frame = OutputConf(OutputPort.A, LOG_ECOM_0, LogId.EKF_NAV, OutputRate.HZ_20).frame()
    assert (frame.msg_class, frame.msg_id) == (0x10, 30)
    assert frame.payload == bytes([0, 8, 0]) + (10).to_bytes(2, "little")  # port A, id 8, 20 Hz
    assert OutputConf.decode(frame) == OutputConf(OutputPort.A, 0, 8, OutputRate.HZ_20)


@pytest.mark.parametrize(("rate", "period_s"), [
    (OutputRate.HZ_200, 0.005), (OutputRate.HZ_20, 0.05), (OutputRate.HZ_1, 1.0),
    (OutputRate.NEW_DATA, None), (OutputRate.DISABLED, None),
])
def test_a_rate_code_divides_the_200_hz_main_loop(rate, period_s):
    assert rate.period_s == period_s


def test_an_ack_names_the_command_and_its_error_code():
    ack = Ack.decode(Ack(30, CMD_0, 0).frame())
    assert ack == Ack(30, CMD_0, 0) and ack.ok
    assert not Ack(30, CMD_0, 9).ok
    assert Ack(30, CMD_0, 9).frame().payload == b"\x1e\x10\x09\x00"


@pytest.mark.parametrize(("frame", "message"), [
    (Frame(0, CMD_0, b"\x1e\x10"), "ACK payload of 2 bytes"),
    (Frame(1, CMD_0, b"\x1e\x10\x00\x00"), "is not ACK"),
])
def test_a_malformed_ack_is_refused(frame, message):
    with pytest.raises(FrameError, match=message):
        Ack.decode(frame)


def test_an_output_conf_with_an_unknown_rate_code_is_refused():
    frame = Frame(30, CMD_0, bytes([0, 8, 0]) + (7).to_bytes(2, "little"))
    with pytest.raises(FrameError, match="OUTPUT_CONF"):
        OutputConf.decode(frame)
