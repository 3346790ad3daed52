"""Shared fixtures."""

import pytest

import redundancy as rd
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
