import numpy as np
import pytest
from hypothesis import settings

import cylplan

settings.register_profile("cylplan", deadline=None, derandomize=True, max_examples=200)
settings.load_profile("cylplan")


@pytest.fixture(scope="session")
def arm():
    return cylplan.Arm()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_joints(arm, rng, n):
    limits = arm.limits
    return rng.uniform(limits[:, 0], limits[:, 1], size=(n, 4))
