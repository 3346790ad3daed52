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
