import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import tsdesign  # noqa: E402


@pytest.fixture(scope="session")
def a310():
    return tsdesign.load_aircraft("a310")


@pytest.fixture(scope="session")
def quat_model(a310):
    return a310.model(attitude="quaternion")


@pytest.fixture(scope="session")
def euler_model(a310):
    return a310.model(attitude="euler")


@pytest.fixture(scope="session")
def fuzzy(a310):
    return tsdesign.fuzzy_model(a310)


@pytest.fixture(scope="session")
def level_trim(quat_model):
    return quat_model.trim()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_euler_states(rng, n, *, va=(40.0, 200.0), angle=0.6):
    """Random Euler-form A310 states with moderate attitudes."""
    speed = rng.uniform(*va, n)
    alpha = rng.uniform(-0.4, 0.4, n)
    beta = rng.uniform(-0.3, 0.3, n)
    cb = np.cos(beta)
    vel = np.stack([speed * np.cos(alpha) * cb, speed * np.sin(beta), speed * np.sin(alpha) * cb], 1)
    rates = rng.uniform(-0.3, 0.3, (n, 3))
    att = np.stack([rng.uniform(-angle, angle, n), rng.uniform(-angle, angle, n), rng.uniform(-3, 3, n)], 1)
    pos = np.stack([rng.uniform(-1e3, 1e3, n), rng.uniform(-1e3, 1e3, n), rng.uniform(-800, -50, n)], 1)
    return np.concatenate([vel, rates, att, pos], axis=1)


def random_inputs(rng, n):
    return np.stack([rng.uniform(0.95, 1.6, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.4, 0.3, n),
                     rng.uniform(-0.3, 0.3, n)], axis=1)
