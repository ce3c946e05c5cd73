"""Output files appear whole or not at all; an output folder holds one run's files only."""

import os
import stat

import pytest

from paddy.errors import ConfigError
from paddy.outputs import OutputFolder, atomic_open, atomic_path, write_text_atomic

# --- one file ----------------------------------------------------------------------------------


def test_a_written_file_replaces_the_old_one_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text("old")
    write_text_atomic(path, "new")
    assert path.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_a_write_that_fails_part_way_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    path = tmp_path / "route.csv"
    path.write_text("old,complete\n")
    with pytest.raises(RuntimeError, match="disk pulled"), atomic_open(path) as fh:
        fh.write("new,half")
        raise RuntimeError("disk pulled")
    assert path.read_text() == "old,complete\n"
    assert [p.name for p in tmp_path.iterdir()] == ["route.csv"]


def test_the_temporary_lies_beside_the_target_keeping_its_suffix_for_savefig(tmp_path):
    with atomic_path(tmp_path / "plan.png") as temp:
        assert temp.parent == tmp_path and temp.suffix == ".png"
        assert temp.name.startswith(".plan.tmp-")
        assert not (tmp_path / "plan.png").exists()  # not there until complete
        temp.write_bytes(b"\x89PNG")
    assert (tmp_path / "plan.png").read_bytes() == b"\x89PNG"


def test_a_written_file_gets_the_usual_permissions_not_a_private_temporary_file(tmp_path):
    umask = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "metrics.json", "{}")
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "metrics.json").stat().st_mode) == 0o644  # 0o666 & ~0o022


def test_a_file_that_cannot_be_written_is_a_config_error_naming_it(tmp_path):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ConfigError, match=r"cannot write .*a_file/route\.csv: Not a directory"):
        write_text_atomic(tmp_path / "a_file" / "route.csv", "x")


# --- the output folder -----------------------------------------------------------------------

NAMES = ("route.csv", "summary.json", "plan.png")


def previous_run(folder):
    folder.mkdir()
    for name in (*NAMES, "notes.txt", ".summary.tmp-1a2b3c4d.json"):
        (folder / name).write_text("previous run")


def test_entering_removes_this_commands_files_and_leftover_temporaries_only(tmp_path):
    previous_run(tmp_path / "out")
    with OutputFolder(tmp_path / "out", NAMES):
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["notes.txt"]


def test_a_failed_run_leaves_none_of_its_files_neither_old_nor_new(tmp_path):
    previous_run(tmp_path / "out")
    with pytest.raises(ConfigError, match="planning failed"), \
            OutputFolder(tmp_path / "out", NAMES) as out:
        write_text_atomic(out / "route.csv", "this run")
        raise ConfigError("planning failed")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["notes.txt"]


def test_a_successful_run_keeps_what_it_wrote(tmp_path):
    with OutputFolder(tmp_path / "new" / "out", NAMES) as out:
        write_text_atomic(out / "route.csv", "this run")
    assert (tmp_path / "new" / "out" / "route.csv").read_text() == "this run"


def test_an_input_inside_the_folder_is_never_removed(tmp_path):
    previous_run(tmp_path / "out")
    with pytest.raises(ConfigError), \
            OutputFolder(tmp_path / "out", NAMES, inputs=[tmp_path / "out" / "route.csv"]):
        raise ConfigError("simulation failed")
    assert (tmp_path / "out" / "route.csv").read_text() == "previous run"
    assert not (tmp_path / "out" / "summary.json").exists()


def test_only_this_commands_files_can_be_asked_for(tmp_path):
    with OutputFolder(tmp_path, NAMES) as out, pytest.raises(ValueError, match="trajectory"):
        out / "trajectory.csv"


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("a_file", "output folder {tmp}/a_file is a file, not a folder"),
        ("a_file/out", "cannot create output folder {tmp}/a_file/out: Not a directory"),
    ],
)
def test_a_folder_that_cannot_be_made_is_a_config_error(tmp_path, where, message):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ConfigError) as refused, OutputFolder(tmp_path / where, NAMES):
        pass
    assert str(refused.value) == message.format(tmp=tmp_path)
