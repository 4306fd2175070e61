"""``python -m vem_lights …`` — the command-line entry (see ``vem_lights/cli.py``)."""
import sys

from .cli import main

sys.exit(main())
