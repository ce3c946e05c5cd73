"""`paddy bag info` lists a bag's topics; `paddy bag recover` rebuilds one cut off; both
answer a folder that is no bag with a one-line error and exit 2."""

from __future__ import annotations

from paddy.cli import main

from .test_writer import write_bag


def test_info_lists_each_topic_with_its_type_and_count(tmp_path, capsys):
    write_bag(tmp_path / "bag", 12)
    assert main(["bag", "info", str(tmp_path / "bag")]) == 0
    out = capsys.readouterr().out
    assert "12 messages over 0.110 s" in out
    assert out.splitlines()[1].split() == ["/chatter", "std_msgs/msg/String", "12"]


def test_recover_rebuilds_a_bag_that_was_not_closed_so_that_info_reads_it(tmp_path, capsys):
    write_bag(tmp_path / "bag", 50)
    (tmp_path / "bag" / "metadata.yaml").unlink()
    assert main(["bag", "info", str(tmp_path / "bag")]) == 2
    assert "was not closed" in capsys.readouterr().err
    assert main(["bag", "recover", str(tmp_path / "bag")]) == 0
    assert "50 messages on 1 topics in 1 files" in capsys.readouterr().out
    assert main(["bag", "info", str(tmp_path / "bag")]) == 0


def test_a_folder_that_is_no_bag_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["bag", "recover", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("paddy bag: error: no bag at")
