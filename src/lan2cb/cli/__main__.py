"""``python -m lan2cb.cli``."""

from . import main

main()
