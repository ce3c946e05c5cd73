"""`paddy bench drivers --json`: the hardware drivers' figures, in one JSON object.

- the sbgECom decoder on one core: frames/s and MB/s of the emulated Ellipse at its 200 Hz
  worst case (`paddy.bench.sbgecom`), against what 200 Hz needs (target >= 100x);
- fuzzing: at least 1 MB of random and mutated bytes into each decoder (sbgECom, the four
  Dynamixel packet readers, the EPS frames); bytes tried, frames rejected, crashes (target 0);
- the drivers as processes against the emulated devices (`paddy_drivers.bench`): latency
  from a frame's last byte to the published message (p50/p99, target p99 < 5 ms), the
  watchdog's reaction (target: its timeout plus one period), the reconnection after the
  pseudo-terminal vanishes and comes back;
- hardware in the loop: the lockstep graph through the drivers and the emulated devices
  (`hil.launch.yaml`) against `paddy.sim.scenario.simulate` on the same route and seed
  (lateral RMSE of both).
Needs the colcon overlay (`scripts/env.sh`) for the driver and loop figures.
"""

from __future__ import annotations

import argparse
import os
import random
import tempfile
from pathlib import Path

from paddy.bench import require_positive
from paddy.bench.dynamixel import codec_fuzz
from paddy.bench.sbgecom import decoder_fuzz, decoder_throughput
from paddy.devices.eps.fuzz import fuzz_eps
from paddy.errors import PaddyError
from paddy.field import FIELD_SPEC_HELP, load_field

FUZZ_BYTES = 1 << 20
"""Bytes fed to each decoder."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="seed of the fuzzing and the loop")
    parser.add_argument("--field", default="default", help=f"the loop's field: {FIELD_SPEC_HELP}")
    parser.add_argument("--hil-time-s", type=float, default=300.0, metavar="S",
                        help="simulated seconds of the hardware-in-the-loop drive")
    parser.add_argument("--fuzz-bytes", type=int, default=FUZZ_BYTES, metavar="N",
                        help="bytes fed to each decoder (the target: at least 1 MB)")
    parser.add_argument("--stream-s", type=float, default=60.0, metavar="S",
                        help="seconds of the 200 Hz Ellipse stream the throughput is timed on")


def run(args: argparse.Namespace) -> dict:
    require_positive(args, "hil_time_s", "fuzz_bytes", "stream_s")
    try:
        from paddy_drivers import bench as drivers
    except ImportError as exc:
        raise PaddyError(f"the drivers bench needs ROS 2 and the colcon overlay (run it "
                         f"under scripts/env.sh): {exc}") from exc
    row: dict = dict(decoder_throughput(seconds=args.stream_s))
    row.update(fuzz(args.seed, args.fuzz_bytes))
    domain = int(os.environ.get("ROS_DOMAIN_ID") or random.randint(1, 49))
    row.update(drivers.ellipse_latency(domain))
    row.update(drivers.throttle_watchdog(domain))
    row.update(drivers.ellipse_reconnect(domain))
    row.update(hardware_in_the_loop(args.field, args.hil_time_s, args.seed))
    return row


def fuzz(seed: int, n_bytes: int = FUZZ_BYTES) -> dict[str, int]:
    """The three decoders fuzzed with `n_bytes` each; totals and each decoder's. A crash
    is an exception, a Dynamixel packet accepted that does not re-encode to its bytes, or
    a corrupted EPS frame that yielded a value."""
    sbg = decoder_fuzz(n_bytes=n_bytes, seed=seed)
    dxl = codec_fuzz(n_bytes=n_bytes, seed=seed)
    eps = fuzz_eps(n_bytes, seed=seed)
    parts = {
        "sbg": (sbg["fuzz_bytes"], sbg["fuzz_rejected_frames"], sbg["fuzz_crashes"]),
        "dxl": (dxl["dxl_fuzz_bytes"], dxl["dxl_fuzz_rejected_frames"],
                dxl["dxl_fuzz_crashes"] + dxl["dxl_fuzz_mismatches"]),
        "eps": (eps.bytes, eps.rejected_frames, eps.crashes + eps.corrupted_accepted),
    }
    figures = {
        "fuzz_bytes": sum(p[0] for p in parts.values()),
        "fuzz_rejected_frames": sum(p[1] for p in parts.values()),
        "fuzz_crashes": sum(p[2] for p in parts.values()),
    }
    for name, (tried, rejected, crashes) in parts.items():
        figures |= {f"fuzz_{name}_bytes": tried, f"fuzz_{name}_rejected_frames": rejected,
                    f"fuzz_{name}_crashes": crashes}
    # a random 8-byte frame passes the checksum and the counter with chance 1/4096
    figures["fuzz_eps_random_accepted"] = eps.random_accepted
    return figures


def hardware_in_the_loop(field: str, seconds: float, seed: int) -> dict[str, float]:
    """`seconds` of `field`'s route through the drivers and the emulated devices, and the
    same in process; both lateral RMSE and boundary violations, the loop's real-time factor."""
    from paddy_bringup.demo import Drive, graph_run, in_process_run

    with tempfile.TemporaryDirectory(prefix="paddy-bench-hil-") as folder:
        drive = Drive(
            field=load_field(field), logs=Path(folder) / "logs", bag=Path(folder) / "bag",
            launch="hil.launch.yaml",
            launch_args={"device_dir": str(Path(folder) / "devices"),
                         "can_udp_port": str(random.randint(40_000, 49_999))},
            seed=seed, max_time_s=seconds,
        )
        hil = graph_run(drive).result
    direct = in_process_run(drive, hil.route).metrics()
    loop = hil.metrics()
    return {
        "hil_lateral_rmse_m": loop["lateral_rmse_m"],
        "direct_lateral_rmse_m": direct["lateral_rmse_m"],
        "hil_boundary_violations": loop["boundary_violations"],
        "direct_boundary_violations": direct["boundary_violations"],
        "hil_time_s": loop["time_s"],
        "hil_realtime_factor": loop["realtime_factor"],
    }
