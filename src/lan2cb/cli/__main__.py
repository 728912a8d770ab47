"""``python -m lan2cb.cli``."""

from . import app

app()
