"""Shared fixtures."""

import os

# the tests hold the compiled kernels to their references: a cold cache compiles them here
# (with progress) instead of running them interpreted meanwhile; test_interpreted.py and
# test_warmup.py try both first runs in fresh processes
os.environ["REDUNDANCY_FIRST_RUN"] = "compile"

import pytest  # noqa: E402

import redundancy as rd  # noqa: E402
from redundancy.reproduce import scenario_dir


@pytest.fixture(scope="session")
def runs():
    """``runs(name)``: the log columns of a shipped scenario, each run once per session."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = rd.load_scenario(scenario_dir() / f"{name}.toml").run().columns
        return cache[name]

    return get


#: The slowest tests (cold compiles in fresh processes, coal-checked random scenes, the
#: whole reproduction), started first, so that pytest-xdist's workers finish together
#: instead of one of them starting a two-minute test at the end (docs/testing.md).
SLOW_FIRST = (
    "test_warmup.py::test_cold_cache",
    "test_interpreted.py::test_a_cold_first_run",
    "test_claims.py::",
    "test_limits.py::test_random_scenes_keep_every_limit",
    "test_warmup.py::test_a_first_distance_query",
)


def pytest_collection_modifyitems(items):
    def rank(item):
        return next((i for i, s in enumerate(SLOW_FIRST) if s in item.nodeid), len(SLOW_FIRST))

    items.sort(key=rank)  # stable: the rest keep their order
