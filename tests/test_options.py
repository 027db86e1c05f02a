import dataclasses

import pytest

from pintrack.errors import InitError, NameNotFoundError
from pintrack.options import PRESETS, TrackerOptions


def test_every_preset_is_a_valid_option_set_and_the_default_is_named_pintrack():
    for name, make in PRESETS.items():
        options = make()
        assert isinstance(options, TrackerOptions), name
        options.validate()
    assert PRESETS["pintrack"]() == TrackerOptions()
    # the presets differ from the default where their docs say they do
    assert PRESETS["flow"]().flow_init and not TrackerOptions().flow_init
    assert PRESETS["paper"]().iterations == 1 and PRESETS["paper"]().levels == 1
    assert PRESETS["fast"]().fine_iterations == 0 != TrackerOptions().fine_iterations


def test_the_options_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TrackerOptions().levels = 3  # type: ignore[misc]


@pytest.mark.parametrize(("option", "value"), [("max_points", 0), ("margin", -1), ("min_facing", 1.5),
                                               ("damping", -1e-3), ("reparam_from_deg", 95.0), ("levels", -1),
                                               ("iterations", 0), ("fine_iterations", -1), ("search_every", 0),
                                               ("search_min_seen", 1.5), ("blas_threads", -1),
                                               ("sweep_every", -1), ("seed", -1)])
def test_an_option_out_of_its_range_is_refused_naming_it(option, value):
    with pytest.raises(InitError, match=f"tracker option {option}={value!r} must be within"):
        TrackerOptions(**{option: value}).validate()


def test_a_recall_confidence_out_of_order_is_refused():
    with pytest.raises(InitError, match=r"recall_confidence \(0.9, 0.5\) must be"):
        TrackerOptions(recall_confidence=(0.9, 0.5)).validate()


def test_an_unknown_recall_trigger_is_refused_with_the_valid_ones():
    with pytest.raises(NameNotFoundError, match=r"recall trigger 'modle' not in \[background, model\]"):
        TrackerOptions(recall_trigger="modle").validate()


def test_an_unknown_restart_is_refused_with_the_valid_ones():
    with pytest.raises(NameNotFoundError, match=r"restart 'velocty' not in \[flow, plain-flow, velocity\]"):
        TrackerOptions(restarts=("velocty",)).validate()
