"""Pictures of worlds and runs (matplotlib, headless)."""

from .picture import draw_world, save_run_picture

__all__ = ["draw_world", "save_run_picture"]
