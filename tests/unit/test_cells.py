"""The project's CSV cells and ``write_rows`` (``common/cells.py``)."""

from __future__ import annotations

import pytest

from hopper_sim.common.cells import as_is, write_rows

ROWS = [{"a": 1 / 3, "b": 2, "c": "x"}, {"a": 0.1 + 0.2, "b": 3}]


def test_a_float_is_written_to_six_digits_and_a_missing_cell_empty(tmp_path):
    write_rows(tmp_path / "t.csv", ROWS)
    assert (tmp_path / "t.csv").read_bytes() == b"a,b,c\r\n0.333333,2,x\r\n0.3,3,\r\n"


def test_as_is_writes_a_float_as_the_csv_module_does(tmp_path):
    write_rows(tmp_path / "t.csv", ROWS, as_cell=as_is)
    assert (tmp_path / "t.csv").read_text().splitlines()[2] == "0.30000000000000004,3,"


def test_appended_rows_make_the_file_one_write_makes(tmp_path):
    """The header once, where the file is new; the rows after those already there."""
    for row in ROWS:
        write_rows(tmp_path / "appended.csv", [row], ["a", "b", "c"], append=True)
    write_rows(tmp_path / "once.csv", ROWS, ["a", "b", "c"])
    assert (tmp_path / "appended.csv").read_bytes() == (tmp_path / "once.csv").read_bytes()


def test_a_key_outside_the_columns_is_an_error_unless_ignored(tmp_path):
    with pytest.raises(ValueError):
        write_rows(tmp_path / "t.csv", ROWS, ["a", "b"])
    write_rows(tmp_path / "t.csv", ROWS, ["a", "b"], extra="ignore")
    assert (tmp_path / "t.csv").read_text().splitlines()[0] == "a,b"
