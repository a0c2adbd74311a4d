import os

import pytest

from solvers.output_capture import captured_descriptor, read_text


@pytest.mark.parametrize("descriptor", [1, 2])
def test_c_level_writes_go_to_the_file_and_only_inside_the_block(tmp_path, capfd, descriptor):
    target = tmp_path / "captured.txt"
    os.write(descriptor, b"before\n")
    with captured_descriptor(descriptor, str(target)):
        os.write(descriptor, b"Cannot set feasibility tolerance to small value without GMP\n")
    os.write(descriptor, b"after\n")
    assert read_text(str(target)) == "Cannot set feasibility tolerance to small value without GMP\n"
    out, err = capfd.readouterr()
    assert (out if descriptor == 1 else err) == "before\nafter\n"


def test_descriptor_is_restored_when_the_block_raises(tmp_path, capfd):
    with pytest.raises(RuntimeError):
        with captured_descriptor(2, str(tmp_path / "captured.txt")):
            raise RuntimeError("solver failed")
    os.write(2, b"visible\n")
    assert capfd.readouterr().err == "visible\n"


def test_bad_descriptor_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="descriptor"):
        with captured_descriptor(0, str(tmp_path / "x")):
            pass
    assert read_text(str(tmp_path / "missing.txt")) == ""
