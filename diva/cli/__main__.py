"""``python -m diva.cli``: the `diva` command."""

import sys

from diva.cli import main

if __name__ == "__main__":
    sys.exit(main())
