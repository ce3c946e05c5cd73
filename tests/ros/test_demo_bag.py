"""The demo records its graph run to a bag and reports from it: the bag opens with rosbags
and with the mcap library, every message the lockstep loop published while it recorded is in
it, `paddy report` on it gives the demo's graph figures, and the bag replayed at 10x and
recorded again gives the same report."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from paddy.bag.reader import open_bag
from paddy.cli import main
from paddy.messages import stamp_ns

from .bags import RecorderCounts
from .graph import node_action, spin_until

pytestmark = pytest.mark.ros

DRIVE_S = 150.0
"""Simulated seconds: the entry path and the first tracks of the default field."""
PERIOD_NS = 50_000_000
"""The simulator's 20 Hz."""
RUN_TOPICS = ("/route", "/field_boundary", "/machine_description", "/sim/ground_truth",
              "/sim/joint_states", "/tracking_status", "/ins/odometry", "/ins/nav_sat_fix",
              "/ins/imu", "/cmd", "/cmd_safe", "/clock", "/diagnostics")
"""Topics the demo's graph publishes, all of which its bag must hold."""
PERIODIC = ("/sim/ground_truth", "/sim/joint_states", "/ins/odometry", "/ins/nav_sat_fix")
"""Stamped once per simulated period."""
SAME_RUN = ("lateral_rmse_m", "lateral_max_m", "heading_rmse_deg", "work_samples", "time_s",
            "distance_m", "covered_pct", "skipped_pct", "boundary_violations",
            "errors_by_kind", "stops", "final_state", "trajectory_source", "machine")
"""Figures of what the tractor did, which a replay must not change (the wall-clock ones,
realtime_factor, do change)."""


@pytest.fixture(scope="module")
def demo(domain_id, tmp_path_factory) -> Path:
    """The output folder of a demo run of DRIVE_S simulated seconds."""
    out = tmp_path_factory.mktemp("demo")
    run = subprocess.run([sys.executable, "-m", "paddy_bringup.demo", "--max-time-s",
                          str(DRIVE_S), "--out", str(out)], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    return out


def mcap_counts(bag: Path) -> Counter[str]:
    counts: Counter[str] = Counter()
    for path in bag.glob("*.mcap"):
        with path.open("rb") as stream:
            for _, channel, _ in make_reader(stream).iter_messages():
                counts[channel.topic] += 1
    return counts


def test_the_bag_opens_with_rosbags_and_the_mcap_library_alike_with_every_topic(demo):
    bag = demo / "bag"
    with open_bag(bag) as opened:
        counts = {name: topic.count for name, topic in opened.topics.items()}
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    listed = {t["topic_metadata"]["name"]: t["message_count"]
              for t in info["topics_with_message_count"]}
    assert counts == listed
    assert {t: n for t, n in counts.items() if n} == dict(mcap_counts(bag))
    assert set(RUN_TOPICS) <= set(counts)
    for latched in ("/route", "/field_boundary", "/machine_description"):
        assert counts[latched] == 1, latched


def test_every_period_the_loop_published_while_recording_is_in_the_bag(demo):
    with open_bag(demo / "bag") as bag:
        stamps = {topic: np.array([stamp_ns(r.message.header.stamp) for r in bag.records([topic])])
                  for topic in PERIODIC}
    for topic in PERIODIC:  # no sample twice, none missing
        steps = np.diff(np.sort(stamps[topic]))
        assert len(steps) > DRIVE_S * 20, topic
        assert steps.min() > 0 and steps.max() <= PERIOD_NS + 1, (  # 1 ns: rounding
            topic, sorted(set(steps.tolist()) - {PERIOD_NS, PERIOD_NS - 1, PERIOD_NS + 1}))


def test_paddy_report_on_the_bag_gives_the_demos_graph_figures(demo, tmp_path, capsys):
    assert main(["report", str(demo / "bag"), "--max-time-s", str(DRIVE_S),
                 "--out", str(tmp_path / "report")]) == 0
    reported = json.loads((tmp_path / "report" / "metrics.json").read_text())
    figures = json.loads((demo / "metrics.json").read_text())
    # the bag logs simulated time: the report reads 1x, the demo timed the drive
    wall = {"frame", "realtime_factor"}
    assert {k: v for k, v in reported.items() if k not in wall} == {
        k: v for k, v in figures["graph"].items() if k not in wall}
    assert reported["realtime_factor"] == pytest.approx(1.0, abs=0.01)
    assert figures["graph"]["realtime_factor"] > 1.0
    assert reported["trajectory_source"] == "ground_truth"
    assert figures["graph"]["lateral_rmse_m"] == pytest.approx(
        figures["in_process"]["lateral_rmse_m"], rel=0.02)
    assert figures["graph"]["boundary_violations"] == figures["in_process"][
        "boundary_violations"] == 0
    assert "Traceback" not in capsys.readouterr().err


def test_the_bag_replayed_at_10x_and_recorded_again_reports_the_same_run(
        demo, client, start_graph, tmp_path):
    counts = RecorderCounts(client)
    replayed = tmp_path / "replayed"
    recording = start_graph(node_action("paddy_bag", "recorder", params={
        "bag": str(replayed), "discovery_period_s": 0.1}))
    # the player's publishers appear 3 s before its first message: the recorder up by then
    assert spin_until(client, lambda: "recording to" in recording.logs["recorder"].read_text(),
                      60.0), recording.logs["recorder"].read_text()
    playing = start_graph(node_action("paddy_bag", "player", params={
        "bag": str(demo / "bag"), "rate": 10.0, "start_delay_s": 3.0}))
    assert playing.processes["player"].wait(timeout=300.0) == 0, \
        playing.logs["player"].read_text()
    with open_bag(demo / "bag") as source:
        expected = {t: source.topics[t].count for t in ("/sim/ground_truth", "/tracking_status")}
    assert spin_until(client, lambda: counts.reached(expected), 60.0), counts.values
    assert recording.stop() == {"recorder": 0}, recording.logs["recorder"].read_text()
    counts.close()
    with open_bag(replayed) as copy:
        assert {t: copy.topics[t].count for t in expected} == expected
    for name, bag in (("original", demo / "bag"), ("replayed", replayed)):
        assert main(["report", str(bag), "--out", str(tmp_path / name)]) == 0
    original, again = (json.loads((tmp_path / name / "metrics.json").read_text())
                       for name in ("original", "replayed"))
    assert {k: again[k] for k in SAME_RUN} == {k: original[k] for k in SAME_RUN}
