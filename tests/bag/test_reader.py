"""A bag that cannot be read as asked says so in one line: which bag, and what is wrong."""

from __future__ import annotations

import pytest

from paddy.bag.reader import BagError, open_bag

from .test_writer import write_bag


def test_a_missing_folder_a_file_and_a_folder_without_a_bag_are_no_bags(tmp_path):
    with pytest.raises(BagError, match="no bag at"):
        open_bag(tmp_path / "missing")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(BagError, match="is not a bag: a rosbag2 bag is a folder"):
        open_bag(tmp_path / "notes.txt")
    with pytest.raises(BagError, match=r"is not a bag: no metadata\.yaml and no \.mcap"):
        open_bag(tmp_path)


def test_a_bag_cut_short_is_named_with_how_to_rebuild_it(tmp_path):
    write_bag(tmp_path / "bag", 100)
    [path] = (tmp_path / "bag").glob("*.mcap")
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(BagError, match=r"cannot be read .*paddy bag recover"):
        open_bag(tmp_path / "bag")


def test_a_reader_asking_for_topics_the_bag_lacks_is_told_which_and_what_there_is(tmp_path):
    write_bag(tmp_path / "bag", 3)
    with open_bag(tmp_path / "bag" / "metadata.yaml") as bag:
        with pytest.raises(BagError, match=r"no messages on /route, /tracking_status \(it has: "
                                           r"/chatter\)"):
            bag.require("/route", "/tracking_status", "/chatter")
        with pytest.raises(BagError, match="has no topic /route"):
            list(bag.raw(["/route"]))
