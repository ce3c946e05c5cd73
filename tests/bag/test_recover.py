"""A bag whose recorder was cut off loses at most the chunk it had open: `recover` rebuilds
the folder from what is on disk, and the rebuilt bag reads like any closed one."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from paddy.bag.reader import BagError, open_bag
from paddy.bag.recover import recover

from .test_writer import LATCHED, REPO, text, write_bag

CHUNK_BYTES = 2_000
MESSAGE_BYTES = len(text(10_000))
PER_CHUNK = CHUNK_BYTES // MESSAGE_BYTES + 1
"""The most messages one open chunk holds (a chunk closes once it reaches CHUNK_BYTES)."""

WRITER = f"""
import sys
from paddy.bag.types import MessageTypes
from paddy.bag.writer import BagTopic, BagWriter
from tests.bag.test_writer import LATCHED, text
writer = BagWriter(sys.argv[1], types=MessageTypes(), chunk_bytes={CHUNK_BYTES},
                   split_bytes=20_000)
writer.add_topic(BagTopic("/chatter", "std_msgs/msg/String", (LATCHED,)))
i = 0
while True:
    writer.write("/chatter", i, text(i))
    i += 1
    print(i, flush=True)
"""


def read_back(folder) -> list[str]:
    with open_bag(folder) as bag:
        return [record.message.data for record in bag.records()]


def test_a_writer_killed_with_sigkill_loses_at_most_its_open_chunk(tmp_path):
    bag = tmp_path / "bag"
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(bag)], stdout=subprocess.PIPE,
                              text=True, cwd=REPO)
    for line in writer.stdout:
        if int(line) >= 5_000:
            break
    writer.kill()
    written = int(line)
    written += sum(1 for _ in writer.stdout)  # what it printed before the kill landed
    writer.wait()
    with pytest.raises(BagError, match="was not closed"):
        open_bag(bag)
    found = recover(bag)
    messages = read_back(bag)
    assert messages == [f"message {i}" for i in range(len(messages))]  # a prefix, in order
    # it prints each count after the write, so one message more may be on disk
    assert written - PER_CHUNK <= found.messages == len(messages) <= written + 1
    assert found.topics == {"/chatter": found.messages} and len(found.rewritten) == 1


@pytest.mark.parametrize("cut", [0.2, 0.5, 0.77, 0.99])
def test_a_file_cut_anywhere_gives_back_every_whole_chunk_before_the_cut(tmp_path, cut):
    write_bag(tmp_path / "bag", 2_000, chunk_bytes=CHUNK_BYTES)
    (tmp_path / "bag" / "metadata.yaml").unlink()
    [path] = (tmp_path / "bag").glob("*.mcap")
    data = path.read_bytes()
    path.write_bytes(data[: int(cut * len(data))])
    found = recover(tmp_path / "bag")
    messages = read_back(tmp_path / "bag")
    assert messages == [f"message {i}" for i in range(found.messages)]
    assert found.messages >= int(cut * 2_000) - 2 * PER_CHUNK  # chunks of equal size
    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    assert info["message_count"] == found.messages
    assert info["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] == [
        LATCHED]


def test_a_closed_bag_is_left_as_it_was(tmp_path):
    write_bag(tmp_path / "bag", 300, split_bytes=2_000, chunk_bytes=500)
    before = {p.name: p.read_bytes() for p in (tmp_path / "bag").glob("*.mcap")}
    found = recover(tmp_path / "bag")
    assert found.rewritten == () and found.messages == 300 and found.files == len(before)
    assert {p.name: p.read_bytes() for p in (tmp_path / "bag").glob("*.mcap")} == before
    assert read_back(tmp_path / "bag") == [f"message {i}" for i in range(300)]


def test_a_folder_without_mcap_files_has_nothing_to_recover(tmp_path):
    with pytest.raises(BagError, match="no bag at"):
        recover(tmp_path / "missing")
    with pytest.raises(BagError, match=r"no \.mcap files"):
        recover(tmp_path)
