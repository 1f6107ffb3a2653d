"""Repository-wide pytest set-up (unit tests and the doctests of bikeid_core).

Figures are drawn with the non-interactive Agg backend and closed after each test, so
plotting doctests neither open windows nor accumulate figures.
"""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")
