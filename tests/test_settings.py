import dataclasses

import pytest

from pintrack.errors import NameNotFoundError, OptionError
from pintrack.options import TrackerOptions
from pintrack.settings import parse_settings


def test_values_are_read_as_each_options_type_and_a_later_one_wins():
    got = parse_settings(["recall=true", "gain_range=0.5, 2", "restarts=velocity,flow", "fine_iterations=4",
                          "damping=1e-2", "robust=off", "fine_iterations=6"])
    assert got == {"recall": True, "gain_range": (0.5, 2.0), "restarts": ("velocity", "flow"), "fine_iterations": 6,
                   "damping": 0.01, "robust": False}
    assert type(got["fine_iterations"]) is int and type(got["gain_range"][1]) is float
    assert parse_settings(["restarts="]) == {"restarts": ()}
    options = dataclasses.replace(TrackerOptions.flow(), **got)
    assert options.recall and options.flow_init and options.fine_iterations == 6  # on top of the preset


@pytest.mark.parametrize(("spec", "message"), [
    ("recall=maybe", "recall='maybe' must be true or false"),
    ("levels=1.5", "levels='1.5' must be a whole number, e.g. levels=0"),
    ("damping=fast", "damping='fast' must be a number"),
    ("damping=inf", "must be finite"),
    ("gain_range=0.5", "gain_range='0.5' needs 2 comma-separated values"),
    ("recall", "'recall' must be NAME=VALUE"),
])
def test_an_unreadable_value_is_refused_naming_it(spec, message):
    with pytest.raises(OptionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_settings([spec])


def test_an_unknown_option_is_refused_with_the_valid_ones():
    valid = r"\[blas_threads, coarsest_width, colour_judge, colour_skin, colour_weight, damping, .*recall,"
    with pytest.raises(NameNotFoundError, match=r"tracker option 'recal' not in " + valid):
        parse_settings(["recal=true"])
