"""``python -m addon bake FILE.blend --frames A-B --out PATTERN [--backend gpu|numpy]``."""

import sys

from .cli import main

sys.exit(main())
