"""Prompts as package data: one Jinja2 template per pipeline stage (StrictUndefined), the expert
template for standardising missions, and compact renderings of the world and of the ``state`` API."""

from .book import PromptBook, expert_template
from .world import describe_now, describe_world, state_reference

__all__ = ["PromptBook", "describe_now", "describe_world", "expert_template", "state_reference"]
