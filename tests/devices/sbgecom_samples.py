"""Builders for the sbgECom tests: one plausible log of each kind, a field frame."""

from __future__ import annotations

from paddy.devices.sbgecom.logs import (
    EkfEuler,
    EkfNav,
    EkfQuat,
    Gps1Hdt,
    Gps1Pos,
    Gps1Vel,
    ImuData,
    ImuShort,
    Log,
    Status,
    UtcTime,
)
from paddy.geo import Georeference

FIELD_FRAME = Georeference(200_000.0, 550_000.0, "EPSG:5186")
"""A field's map frame: Korean central belt TM, origin near 37.5 N 127 E."""
LEVER_ARM_M = (0.3, 0.0, 2.71)
"""The machine description's INS lever arm (`machine.ins.lever_arm_m`)."""

SAMPLE_LOGS: tuple[Log, ...] = (
    Status(1_000, 0x7F, 0, 0x1F, 0x0F, 0, 0),
    UtcTime(2_000, 0x0157, 2026, 12, 17, 6, 30, 15, 250_000_000, 370_215_250),
    ImuData(3_000, 0x3FF, 0.1, -0.2, -9.8, 0.01, -0.02, 0.03, 35.5, 0.0, 0.0, -0.049, 0.0, 0.0,
            0.0),
    ImuShort(4_000, 0x3FF, 104_858, -209_715, -10_276_045, 671_089, -1_342_177, 2_013_266,
             9_088),
    EkfEuler(5_000, 0.01, -0.02, 1.5, 0.002, 0.002, 0.004, 0x2FF4, 0.1, 0.9),
    EkfQuat(6_000, 0.9, 0.1, -0.1, 0.4, 0.002, 0.002, 0.004, 0x2FF4, 0.1, 0.9),
    EkfNav(7_000, 1.0, 0.5, -0.01, 0.02, 0.02, 0.04, 37.5, 127.0, 35.0, 25.0, 0.01, 0.01, 0.02,
           0x2FF4),
    Gps1Vel(8_000, 2 << 6, 370_215_000, 1.0, 0.5, -0.01, 0.02, 0.02, 0.04, 26.5, 1.0),
    Gps1Pos(9_000, 7 << 6, 370_215_000, 37.5, 127.0, 35.0, 25.0, 0.01, 0.01, 0.02),
    Gps1Hdt(10_000, 1 << 6, 370_215_000, 85.9, 0.1, -1.1, 0.2),
)
"""One log of every kind the driver reads (values in the protocol's units)."""
