"""``python -m addon bake FILE.blend --frames A-B --out PATTERN [--backend gpu|numpy]``."""

from .cli import run_and_exit

run_and_exit()  # leaves without the interpreter's teardown (cli.run_and_exit: why)
