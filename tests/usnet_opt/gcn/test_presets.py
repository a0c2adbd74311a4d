import numpy as np
import pytest

from usnet_opt.errors import InvalidParameterError
from usnet_opt.gcn.presets import DEFAULT_WIDTH, GCN_PRESETS, REFERENCE_WIDTH, gcn_settings
from usnet_opt.graph import virtual_distance


def test_paper_and_reference_differ_where_documented():
    paper, ref = GCN_PRESETS["paper"], GCN_PRESETS["reference-code"]
    assert (paper.eta, paper.epsilon, paper.episodes, paper.meta_episodes) == (0.3, 1.0, 50, 400)
    assert (ref.eta, ref.epsilon, ref.episodes, ref.meta_episodes) == (0.25, 0.99, 1000, 500)
    assert paper.eta_reading == ref.eta_reading == "swapped"
    # The authors' code computes d_v = d_min + 0.25 (d_max - d_min).
    assert virtual_distance(100.0, 900.0, ref.eta, eta_reading=ref.eta_reading) == pytest.approx(100.0 + 0.25 * 800.0)
    assert (paper.learning_rate, ref.learning_rate) == (1e-3, 1e-4)
    assert ref.width == REFERENCE_WIDTH == 500 and paper.width == DEFAULT_WIDTH
    assert ref.early_stop and not paper.early_stop
    assert paper.meta_update == "gradient" and ref.meta_update == "adam-delta"
    assert paper.layers == ref.layers == 8 and paper.tau == ref.tau == 1000


def test_fair_default_keeps_the_papers_settings_but_m():
    fair, paper = gcn_settings(), GCN_PRESETS["paper"]
    assert fair.name == "fair" and fair.episodes == 200
    # Beyond M: the stop once the connected best has not improved for 100 episodes, and the
    # hidden products' precision chosen by the swarm's size and the CPU.
    assert (fair.patience, fair.precision) == (100, "auto")
    assert (paper.patience, paper.precision) == (None, "float32")
    assert fair.with_changes(name="paper", episodes=50, patience=None, precision="float32") == paper
    with pytest.raises(InvalidParameterError, match="precision"):
        gcn_settings(precision="float16")


def test_overrides_and_errors():
    assert gcn_settings(width=None).width == DEFAULT_WIDTH
    assert gcn_settings("reference-code", episodes=3).episodes == 3
    with pytest.raises(InvalidParameterError, match="preset"):
        gcn_settings("nope")
    with pytest.raises(InvalidParameterError, match="eta"):
        gcn_settings(eta=1.5)
    with pytest.raises(InvalidParameterError, match="eta_reading"):
        gcn_settings(eta_reading="sideways")
    with pytest.raises(InvalidParameterError, match="patience"):
        gcn_settings(patience=0)
    with pytest.raises(InvalidParameterError, match="output"):
        gcn_settings(output="sphere")
    with pytest.raises(InvalidParameterError, match="option"):
        gcn_settings().with_changes(colour="red")


def test_schedule_and_dict():
    ref = GCN_PRESETS["reference-code"]
    assert [ref.meta_lr_at(u) for u in (0, 99, 100, 249, 250, 499)] == [1e-3, 1e-3, 1e-4, 1e-4, 1e-5, 1e-5]
    d = ref.to_dict()
    assert d["box"] == [1000.0, 1000.0, 100.0] and d["meta_lr_schedule"][0] == [0, 1e-3]


def test_area_is_stored_as_corners_and_fixed_per_plan():
    assert gcn_settings().area is None and gcn_settings().to_dict()["area"] is None
    given = gcn_settings(area=[2250, 2250, 100])
    assert given.area == ((0.0, 0.0, 0.0), (2250.0, 2250.0, 100.0)) == gcn_settings(area=given.area).area
    assert given.to_dict()["area"] == [[0.0, 0.0, 0.0], [2250.0, 2250.0, 100.0]]
    inside = np.array([[5.0, 5.0, 5.0], [995.0, 990.0, 95.0]])
    assert gcn_settings().for_positions(inside).area == ((0.0, 0.0, 0.0), (1000.0, 1000.0, 100.0))
    assert given.for_positions(inside) is given  # an explicit area is kept
    wide = gcn_settings().for_positions(np.array([[-20.0, 5.0, 5.0], [3100.0, 990.0, 95.0]]))
    assert wide.area == ((-20.0, 0.0, 0.0), (3100.0, 1000.0, 100.0))
    for bad in ([1000, 1000], [1000, -1, 100], ((0, 0, 0), (0, 10, 10)), "big"):
        with pytest.raises(InvalidParameterError, match="area"):
            gcn_settings(area=bad)
