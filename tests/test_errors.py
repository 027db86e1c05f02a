import inspect

import pytest

from pintrack import errors
from pintrack.errors import NameNotFoundError, PintrackError


def test_every_error_derives_from_the_one_root():
    classes = [c for _, c in inspect.getmembers(errors, inspect.isclass) if c.__module__ == errors.__name__]
    assert len(classes) >= 8
    assert all(issubclass(c, PintrackError) for c in classes)


def test_a_name_not_found_carries_the_name_and_the_valid_ones():
    err = NameNotFoundError("link", "torsoo", ["torso", "head"])
    assert (err.kind, err.name, err.valid) == ("link", "torsoo", ("torso", "head"))
    # one line as the command line prints it: not KeyError's quoted repr of the message
    assert str(err) == "link 'torsoo' not in [torso, head]"
    with pytest.raises(KeyError):  # callers that look names up in a dict may catch it as one
        raise err
