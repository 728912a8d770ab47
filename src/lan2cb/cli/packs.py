"""``lan2cb kb``: the knowledge base the model reads, behavior packs included (issue 12)."""

from __future__ import annotations

from typing import Annotated

import typer

from ..errors import Lan2cbError
from .common import app, fail_bad_input


@app.command()
def kb(
    pack: Annotated[
        list[str] | None,
        typer.Option(
            "--pack",
            metavar="MODULE_OR_PATH",
            help="A behavior pack (a .py file, a package folder or a module name) to include as "
            "lib.<pack>; repeatable.",
        ),
    ] = None,
    full: Annotated[
        bool,
        typer.Option(
            "--full", help="The full knowledge base (whole docstrings) instead of the compact one."
        ),
    ] = False,
    no_installed: Annotated[
        bool,
        typer.Option(
            "--no-installed",
            help="Leave out the packs installed distributions declare (entry points lan2cb.packs).",
        ),
    ] = False,
) -> None:
    """Print the knowledge base code prompts show the model: lib's parts, then the packs."""
    from ..behaviors.knowledge import knowledge_base, knowledge_base_compact
    from ..behaviors.packs import resolve_packs

    try:
        packs = resolve_packs(
            [(spec, None, "--pack") for spec in pack or []], entry_points=not no_installed
        )
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    text = knowledge_base(packs) if full else knowledge_base_compact(packs)
    typer.echo(text, nl=False)  # exact text: no markup, emoji codes or wrapping
