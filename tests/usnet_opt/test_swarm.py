"""Unit tests of usnet_opt.swarm (seeded connected swarms, positions files)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usnet_opt.errors import DataFileError, DestructionNotFoundError, InvalidParameterError, InvalidPositionsError
from usnet_opt.graph import cluster_labels, is_connected
from usnet_opt.links import DistanceThreshold
from usnet_opt.swarm import (
    available_memory_bytes,
    generate_connected_swarm,
    load_positions,
    paper_density_box,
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


# sha256 of generate_connected_swarm(200, seed=0).tobytes() (and of two more draws by rejection),
# taken before the joined construction was added: the stored results, tests and shipped data
# were all drawn from these arrays.
_REJECTION_DIGESTS = {
    (200, 0, (1000.0, 1000.0, 100.0)): "a3eae2311a45d1bedd30f4ddfe695964281bb7c8dd509807ab7b42504bf3549c",
    (200, 7, (1000.0, 1000.0, 100.0)): "6326ff1ef3490b70903daf05ba6ed88f096dda74bc3ee08d69effc4a2cfb73a2",
    (150, 2, (1000.0, 1000.0, 100.0)): "06270d5d28a5d0f6c46ea560e3f1ca5d23e00de2586360a5319f2ec3f3244c82",
    (50, 3, (300.0, 300.0, 30.0)): "2255f4568f8df50fefe114260984b055fd824efec7082cea3a1b594b338c382c",
}


@pytest.mark.parametrize("n, seed, box", list(_REJECTION_DIGESTS))
def test_swarms_up_to_200_uavs_are_unchanged_bit_for_bit(n, seed, box):
    import hashlib

    for method in ("auto", "rejection"):
        swarm = generate_connected_swarm(n, box=box, seed=seed, method=method)
        assert hashlib.sha256(swarm.tobytes()).hexdigest() == _REJECTION_DIGESTS[(n, seed, box)]


def test_paper_density_box():
    assert paper_density_box(200) == (1000.0, 1000.0, 100.0)
    x, y, z = paper_density_box(10_000)
    assert x == y == pytest.approx(1000.0 * 50**0.5) and z == 100.0
    with pytest.raises(InvalidParameterError, match="'n' parameter of paper_density_box"):
        paper_density_box(0)


@pytest.mark.parametrize("n", [201, 2000, 10_000])
def test_joined_swarms_at_the_paper_density_are_connected_seeded_and_in_the_box(n):
    box = paper_density_box(n)
    swarm = generate_connected_swarm(n, box=box, seed=3)
    assert swarm.shape == (n, 3) and is_connected(swarm)
    assert np.all(swarm >= 0) and np.all(swarm <= box)
    assert np.array_equal(swarm, generate_connected_swarm(n, box=box, seed=3, method="joined"))
    assert not np.array_equal(swarm, generate_connected_swarm(n, box=box, seed=4))


def test_joined_keeps_the_largest_component_and_moves_only_the_others():
    box = paper_density_box(1000)
    draw = uniform_positions(1000, box, np.random.default_rng(5))
    _, labels = cluster_labels(draw, representation="sparse")
    giant = labels == np.argmax(np.bincount(labels))
    assert 0 < np.count_nonzero(~giant)  # the draw alone is not connected
    swarm = generate_connected_swarm(1000, box=box, seed=5, method="joined")
    assert np.array_equal(swarm[giant], draw[giant])
    assert not np.any(np.all(swarm[~giant] == draw[~giant], axis=1))


def test_joined_connects_where_rejection_gives_up():
    with pytest.raises(DestructionNotFoundError, match="method='joined'"):
        generate_connected_swarm(50, seed=0, max_attempts=3)
    swarm = generate_connected_swarm(50, seed=0, method="joined")
    assert is_connected(swarm) and np.all(swarm <= [1000, 1000, 100])


@settings(max_examples=25, deadline=None)
@given(
    st.integers(1, 60),
    st.tuples(st.floats(1.0, 3000.0), st.floats(1.0, 3000.0), st.floats(1.0, 300.0)),
    st.floats(10.0, 400.0),
    st.integers(0, 2**31 - 1),
)
def test_joined_swarms_are_connected_in_any_box(n, box, radius, seed):
    model = DistanceThreshold(radius)
    swarm = generate_connected_swarm(n, box=box, link_model=model, seed=seed, method="joined")
    assert swarm.shape == (n, 3) and is_connected(swarm, model)
    assert np.all(swarm >= 0) and np.all(swarm <= box)
    assert np.array_equal(swarm, generate_connected_swarm(n, box=box, link_model=model, seed=seed, method="joined"))


def test_bad_method_is_refused():
    with pytest.raises(InvalidParameterError, match="'method' parameter of generate_connected_swarm must be 'auto'"):
        generate_connected_swarm(5, method="grown")


def test_joined_memory_estimate_is_sparse_and_a_huge_box_is_not_free():
    # Rejection at 2,000 UAVs tests connectivity with n x n matrices; joining never does.
    assert swarm_memory_estimate(2000, method="joined") < swarm_memory_estimate(2000, method="rejection") / 5
    assert swarm_memory_estimate(2000) == swarm_memory_estimate(2000, method="joined")
    # At the paper's density about 3 pairs link per UAV: the estimate stays linear in n, and a box
    # far larger than the range still counts its links (plain pair sampling would find none).
    per_uav = [swarm_memory_estimate(n, box=paper_density_box(n)) / n for n in (10_000, 10**8)]
    assert 300 < per_uav[0] < 1000 and per_uav[1] == pytest.approx(per_uav[0], rel=0.05)


def test_cli_writes_a_connected_swarm_at_the_paper_density(tmp_path, capsys):
    import json

    from usnet_opt.cli import main

    out = tmp_path / "large.npy"
    assert main(["swarm", "--n", "2000", "--seed", "1", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["box_m"] == pytest.approx(list(paper_density_box(2000))) and summary["method"] == "auto"
    swarm = load_positions(out)
    assert swarm.shape == (2000, 3) and is_connected(swarm) and np.all(swarm <= paper_density_box(2000))


def test_an_oversized_joined_request_is_refused_before_any_work(monkeypatch):
    import usnet_opt.swarm as swarm_module

    asked = []
    monkeypatch.setattr(swarm_module, "available_memory_bytes", lambda: asked.append(1) or 10**9)
    monkeypatch.setattr(swarm_module, "uniform_positions", lambda *a, **k: pytest.fail("drew positions"))
    monkeypatch.setattr(swarm_module, "cluster_labels", lambda *a, **k: pytest.fail("built a graph"))
    with pytest.raises(InvalidParameterError, match=r"Got 100000000 instead: generating 100000000 UAVs .* needs about"):
        generate_connected_swarm(100_000_000, box=paper_density_box(100_000_000))
    assert asked == [1]  # refused on the estimate alone: the memory was read once, nothing was drawn
