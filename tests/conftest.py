"""Shared test fixtures.

``chapter_results(name)`` loads ``results/<name>.json``. When the file is missing the
test is skipped, unless ``BIKEID_REQUIRE_RESULTS=1`` (set by ``make test``, which
executes the notebooks first), in which case it fails.
"""
import json
import os

import pytest

from bikeid_core.config import results_dir


@pytest.fixture
def chapter_results():
    def load(name):
        path = results_dir() / f"{name}.json"
        if not path.exists():
            if os.environ.get("BIKEID_REQUIRE_RESULTS", "") == "1":
                pytest.fail(f"{path} missing: the '{name}' notebook did not write its results")
            pytest.skip(f"{path} missing: execute the notebooks first (make test)")
        return json.loads(path.read_text())

    return load
