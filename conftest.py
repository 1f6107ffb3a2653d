"""Repository-wide pytest set-up (unit tests and the doctests of bikeid_core).

Figures are drawn with the non-interactive Agg backend and closed after each test, so
plotting doctests neither open windows nor accumulate figures. The executed notebooks are
collected first, the slowest first (:data:`SLOW_NOTEBOOKS`), so that with one pytest worker per
core (``make test``) the long items start at once and the short unit tests fill the end.
"""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


#: Notebooks that take longest in ``make test`` (chapter 8's method study, chapter 4's chain, the
#: identify page, chapter 3), started first; the other notebooks follow in their usual order.
SLOW_NOTEBOOKS = ("08_which_method", "04_parametric_fitting", "identify_your_runs", "03_fir_identification")


def pytest_collection_modifyitems(items):
    def rank(item):
        path = item.nodeid.split("::")[0]
        if not path.endswith(".ipynb"):
            return len(SLOW_NOTEBOOKS) + 1
        stem = path.rsplit("/", 1)[-1][: -len(".ipynb")]
        return SLOW_NOTEBOOKS.index(stem) if stem in SLOW_NOTEBOOKS else len(SLOW_NOTEBOOKS)

    items.sort(key=rank)   # stable: the order within each rank is kept
