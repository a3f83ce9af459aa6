"""``python -m addon bake FILE.blend --frames A-B --out PATTERN [--backend gpu|numpy]``."""

import os
import sys

from .cli import main

status = main()
# Leave without the interpreter's teardown: the bpy 4.2 wheel crashes there once
# property groups have been attached to an ID type (5.0 does not).  Every frame
# is already complete on disk (written, fsynced, renamed) when main returns.
sys.stdout.flush()
sys.stderr.flush()
os._exit(status)
