"""Shared test set-up: commands that use the default leg store write to a temporary cache
directory, never to the user's (~/.cache/spacecraft-missions/legs)."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_leg_store(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield
