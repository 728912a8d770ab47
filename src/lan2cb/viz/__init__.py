"""Pictures of worlds and runs (matplotlib, headless), the replay GIF and the HTML run report."""

from .animation import StatusFrame, save_gif
from .index import write_index
from .picture import draw_world, save_run_picture
from .report import write_report

__all__ = [
    "StatusFrame",
    "draw_world",
    "save_gif",
    "save_run_picture",
    "write_index",
    "write_report",
]
