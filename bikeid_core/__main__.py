"""``python -m bikeid_core``: the ``bikeid`` command (:mod:`bikeid_core.cli`)."""
import sys

from bikeid_core.cli import main

if __name__ == "__main__":
    sys.exit(main())
