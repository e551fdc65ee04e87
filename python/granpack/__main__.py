"""``python -m granpack``: the command line (granpack.cli)."""
import sys

from .cli import main

sys.exit(main())
