"""``lan2cb export``: a run folder as a ROS 2 recording (MCAP), for Foxglove, ``ros2 bag`` and
rosbags."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import Lan2cbError
from ..wording import plural
from .common import EXIT_INTERRUPTED, _err, _out, app, fail_bad_input


@app.command()
def export(
    run_dir: Annotated[Path, typer.Argument(help="A run folder written by 'lan2cb run'.")],
    mcap: Annotated[
        Path,
        typer.Option(
            "--mcap",
            metavar="FILE",
            help="Write the run as a ROS 2 MCAP recording: /robot<id>/odom (nav_msgs/Odometry), "
            "/object<id>/pose (geometry_msgs/PoseStamped), /lan2cb/status and /lan2cb/events "
            "(std_msgs/String), and the Foxglove scene of the live view (foxglove_msgs): /world "
            "(arena, regions, obstacles), /bodies, /tf, /robots/poses, /objects/poses, /tree and "
            "/log, at the simulated times; for Foxglove, ros2 bag and rosbags.",
        ),
    ],
    force: Annotated[bool, typer.Option("--force", help="Replace an existing FILE.")] = False,
) -> None:
    """Export a run folder as a ROS 2 recording (needs the ros2 extra)."""
    from ..ros2.recording import export_mcap
    from ..runtime.folder import check_out_path

    try:
        check_out_path(mcap, kind="file")  # a name or path too long, a file in its way ...
        if (mcap.exists() or mcap.is_symlink()) and not mcap.is_dir() and not force:
            raise Lan2cbError(f"{mcap}: already exists (use --force to replace it)")
        summary = export_mcap(run_dir, mcap)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    except KeyboardInterrupt:
        _err().print(f"interrupted: {mcap} not written", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    console = _out()
    console.print(
        f"wrote {summary.path}: {plural(summary.total, 'message')} on "
        f"{plural(len(summary.messages), 'topic')} "
        f"({summary.duration_s:g} s of simulated time)",
        markup=False,
    )
    width = max((len(topic) for topic in summary.messages), default=0)
    for topic, count in summary.messages.items():
        console.print(f"  {topic:<{width}}  {count:>7}", markup=False)
