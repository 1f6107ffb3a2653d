"""Chapter 'Does the model fit the rider?': its prose and record without run 105."""
import re

from bikeid_core.config import repo_root
from bikeid_core.report import model_adequacy as rep
from bikeid_core.unavailable import Unavailable


def test_prose_keys_are_the_chapters_glued_names():
    text = (repo_root() / "notebooks" / "09_model_adequacy.md").read_text()
    glued = set(re.findall(r"\{glue:text\}`([A-Za-z_0-9]+)`", text))
    assert glued and glued == set(rep.PROSE_KEYS)


def test_without_run_105_every_number_is_na_and_the_record_names_the_run():
    u = Unavailable([105])
    assert rep.prose(u) == dict.fromkeys(rep.PROSE_KEYS, "n/a")
    assert rep.chapter_results(u) == {"missing_runs": [105]}
