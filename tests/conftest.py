"""Shared fixtures: the model, the typical squat and a few simulated jumps, computed once."""
import json
from importlib import resources

import numpy as np
import pytest

from jumpsim.model import GROUPS, build
from jumpsim.pattern import Pattern
from jumpsim.pose import typical_squat


@pytest.fixture(scope="session")
def model():
    return build()


@pytest.fixture(scope="session")
def squat(model):
    return typical_squat(model)


@pytest.fixture(scope="session")
def example_pattern():
    return Pattern.from_json(resources.files("jumpsim.data").joinpath("example_pattern.json").read_text())


@pytest.fixture(scope="session")
def all_on_pattern():
    n = len(GROUPS)
    return Pattern(np.zeros(n), np.full(n, 0.5), np.ones(n))


@pytest.fixture(scope="session")
def pattern_file(tmp_path_factory, example_pattern):
    path = tmp_path_factory.mktemp("patterns") / "example.json"
    path.write_text(json.dumps(example_pattern.to_dict()))
    return path
