"""Unit tests of usnet_opt.swarm (seeded connected swarms, positions files)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError, InvalidPositionsError
from usnet_opt.graph import is_connected
from usnet_opt.links import DistanceThreshold
from usnet_opt.swarm import (
    available_memory_bytes,
    generate_connected_swarm,
    load_positions,
    save_positions,
    swarm_memory_estimate,
    swarm_memory_shortfall,
    uniform_positions,
)
from validation import strategies as vs


def test_paper_swarm_is_seeded_reproducible_connected_and_in_the_box(swarm200):
    again = generate_connected_swarm(200, seed=0)
    assert np.array_equal(swarm200, again)
    assert swarm200.shape == (200, 3)
    assert is_connected(swarm200)
    assert np.all(swarm200 >= 0) and np.all(swarm200 <= [1000, 1000, 100])
    other = generate_connected_swarm(200, seed=1)
    assert not np.array_equal(swarm200, other) and is_connected(other)


@settings(max_examples=20)
@given(st.integers(2, 40), st.integers(0, 2**31 - 1))
def test_small_swarms_connected_under_their_link_model(n, seed):
    model = DistanceThreshold(150.0)
    swarm = generate_connected_swarm(n, box=(200.0, 200.0, 20.0), link_model=model, seed=seed)
    assert swarm.shape == (n, 3) and is_connected(swarm, model)
    assert np.array_equal(swarm, generate_connected_swarm(n, box=(200.0, 200.0, 20.0), link_model=model, seed=seed))


def test_uniform_positions_use_the_generator():
    first = uniform_positions(5, (10.0, 20.0, 30.0), np.random.default_rng(4))
    second = uniform_positions(5, (10.0, 20.0, 30.0), np.random.default_rng(4))
    assert np.array_equal(first, second)
    assert np.all(first <= [10, 20, 30]) and np.all(first >= 0)


def test_impossible_swarm_raises():
    with pytest.raises(DestructionNotFoundError, match="no connected swarm of 3 UAVs"):
        generate_connected_swarm(3, box=(1e6, 1e6, 1e6), seed=0, max_attempts=5)


@pytest.mark.parametrize(
    "kwargs, name",
    [({"n": 0}, "n"), ({"n": 2.5}, "n"), ({"max_attempts": 0}, "max_attempts"), ({"box": (1.0, -1.0, 1.0)}, "box_m")],
)
def test_bad_generation_arguments(kwargs, name):
    arguments = {"n": 5, **kwargs}
    with pytest.raises(InvalidParameterError, match=f"'{name}' parameter"):
        generate_connected_swarm(**arguments)


@given(st.one_of(vs.swarm_positions(min_n=1, max_n=8), vs.near_duplicate_positions()), st.sampled_from(["csv", "npy"]))
def test_round_trip(tmp_path_factory, positions, suffix):
    path = tmp_path_factory.mktemp("swarm") / f"positions.{suffix}"
    assert save_positions(path, positions) == path
    loaded = load_positions(path)
    assert loaded.dtype == float
    assert np.array_equal(loaded, positions)  # repr() of floats round-trips exactly


def test_save_creates_folders_and_writes_the_header(tmp_path):
    path = save_positions(tmp_path / "a" / "b" / "swarm.csv", np.array([[1.5, 2.0, 3.0]]))
    assert path.read_text().splitlines()[0] == "x,y,z"


def test_csv_with_blank_lines_and_spaced_header(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text(" X , y ,Z\n1,2,3\n\n4,5,6\n")
    assert load_positions(path).tolist() == [[1, 2, 3], [4, 5, 6]]


@pytest.mark.parametrize(
    "content, pattern",
    [
        ("1,2,3\n4,5,6\n", "must start with the header 'x,y,z'"),
        ("", "empty file"),
        ("x,y,z\n1,2\n", "Line 2 .* must have 3 values. Got 2"),
        ("x,y,z\n1,2,3,4\n", "Line 2 .* must have 3 values. Got 4"),
        ("x,y,z\n1,2,3\n1,nan,3\n", "Line 3 .* must hold finite numbers. Got 'nan'"),
        ("x,y,z\n1,inf,3\n", "Line 2 .* finite"),
        ("x,y,z\n1,two,3\n", "Line 2 .* must hold 3 numbers. Got 'two'"),
        ("x,y,z\n\n1,2,3\n\n4,5\n", "Line 5 .* must have 3 values. Got 2"),
        ("x,y,z\n", "must hold at least 1 UAV. Got 0 UAVs"),
        ("x,y,z\n\n  \n", "must hold at least 1 UAV. Got 0 UAVs"),
        ("a,b,c\n1,2,3\n", "header 'x,y,z'"),
    ],
)
def test_bad_csv_files_raise_data_file_error(tmp_path, content, pattern):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(DataFileError, match=pattern):
        load_positions(path)


def test_bad_npy_files_raise_data_file_error(tmp_path):
    wrong_columns = tmp_path / "two.npy"
    np.save(wrong_columns, np.zeros((3, 2)))
    with pytest.raises(DataFileError, match=r"shape \(n, 3\)"):
        load_positions(wrong_columns)
    with_nan = tmp_path / "nan.npy"
    np.save(with_nan, np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(DataFileError, match=r"finite coordinates. Got a NaN or infinite value in array row 0 \(counted"):
        load_positions(with_nan)
    pickled = tmp_path / "obj.npy"
    np.save(pickled, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(DataFileError, match="not a valid .npy array file of numbers: it holds Python objects"):
        load_positions(pickled)
    garbage = tmp_path / "garbage.npy"
    garbage.write_bytes(b"not an npy file")
    with pytest.raises(DataFileError, match="not a valid .npy array file: it does not start with NumPy's .npy header"):
        load_positions(garbage)
    truncated = tmp_path / "truncated.npy"
    np.save(truncated, np.zeros((4, 3)))
    truncated.write_bytes(truncated.read_bytes()[:-20])
    with pytest.raises(DataFileError, match="not a valid .npy array file"):
        load_positions(truncated)
    empty = tmp_path / "empty.npy"
    np.save(empty, np.zeros((0, 3)))
    with pytest.raises(DataFileError, match="at least 1 UAV. Got 0 UAVs"):
        load_positions(empty)
    assert load_positions(empty, min_count=0).shape == (0, 3)
    with pytest.raises(DataFileError, match="at least 3 UAVs. Got 0 UAVs"):
        load_positions(empty, min_count=3)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DataFileError, match="does not exist"):
        load_positions(tmp_path / "nope.csv")
    with pytest.raises(DataFileError, match="does not exist or is not a file"):
        load_positions(tmp_path)
    assert issubclass(DataFileError, OSError)


def test_saving_bad_positions_raises():
    with pytest.raises(InvalidPositionsError, match="'positions' parameter of save_positions"):
        save_positions("unused.csv", np.array([[np.nan, 0, 0]]))


def test_save_refuses_unknown_suffixes_and_keeps_upper_case_ones(tmp_path):
    with pytest.raises(InvalidParameterError, match="'path' parameter of save_positions must be a file name ending in .csv or .npy"):
        save_positions(tmp_path / "s.txt", np.zeros((1, 3)))
    assert not (tmp_path / "s.txt").exists()
    path = save_positions(tmp_path / "S.NPY", np.ones((2, 3)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["S.NPY"]
    assert load_positions(path).tolist() == [[1.0] * 3] * 2


def test_memory_estimate_grows_with_the_linked_pairs():
    small, dense_edge, sparse = (swarm_memory_estimate(n) for n in (200, 3000, 30_000))
    assert small < dense_edge < sparse
    # Measured peak of the sparse test at 30,000 UAVs in the paper's box: 1.3 GB.
    assert 1.0e9 < sparse < 2.5e9
    # A box the link range spans links every pair: n (n - 1) / 2 pairs.
    assert swarm_memory_estimate(4000, box=(10.0, 10.0, 10.0)) > 100 * 4000 * 3999 / 2
    assert swarm_memory_shortfall(200) is None
    available = available_memory_bytes()
    assert available is None or available > 0


def test_a_swarm_that_cannot_fit_is_refused_before_allocating(monkeypatch):
    import usnet_opt.swarm as swarm_module

    monkeypatch.setattr(swarm_module, "available_memory_bytes", lambda: 10**9)

    def no_draws(*args, **kwargs):
        raise AssertionError("drew positions although the swarm cannot fit")

    monkeypatch.setattr(swarm_module, "uniform_positions", no_draws)
    with pytest.raises(InvalidParameterError, match=r"'n' parameter of generate_connected_swarm must be small enough .* "
                       r"Got 100000 instead: generating 100000 UAVs .* needs about 18.\d GB, and 1.0 GB are available"):
        generate_connected_swarm(100_000)
