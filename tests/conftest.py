"""Test-wide settings: the persistent leg store goes to a temporary folder, never the user's cache.

`mission` commands write solved legs under $XDG_CACHE_HOME by default (mission.store); the tests
run them in-process and as subprocesses, which inherit this environment.
"""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _leg_store_in_a_temporary_cache(tmp_path_factory):
    patch = pytest.MonkeyPatch()
    patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
    yield
    patch.undo()
