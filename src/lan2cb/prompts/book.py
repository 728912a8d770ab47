"""Rendering the stage templates (``templates/*.j2``) with Jinja2 and StrictUndefined."""

from __future__ import annotations

from functools import cached_property
from importlib import resources
from typing import Any

import jinja2

TEMPLATE_PACKAGE = "lan2cb.prompts"


def expert_template() -> str:
    """Our expert template for standardised missions (tasks, dependencies, triggers, finish)."""
    return (resources.files(TEMPLATE_PACKAGE) / "expert_template.md").read_text(encoding="utf-8")


class PromptBook:
    """The stage templates. A missing variable is an error, never an empty string."""

    @cached_property
    def env(self) -> jinja2.Environment:
        return jinja2.Environment(
            loader=jinja2.PackageLoader(TEMPLATE_PACKAGE, "templates"),
            undefined=jinja2.StrictUndefined,
            autoescape=False,
            keep_trailing_newline=False,
            trim_blocks=True,
            lstrip_blocks=True,
        )

    def names(self) -> list[str]:
        """Every template name (without ``.j2``)."""
        return sorted(n.removesuffix(".j2") for n in self.env.list_templates(extensions=["j2"]))

    def render(self, name: str, **variables: Any) -> str:
        """Render ``templates/<name>.j2``; raises jinja2.UndefinedError for a missing variable."""
        return self.env.get_template(f"{name}.j2").render(**variables).strip() + "\n"
