"""Behavior trees: the node model, parsing LLM output, checks against a world, deterministic
semantics (ready actions, status propagation, replans reconciled by what nodes are) and
rendering."""

from .checks import can_run_together, check_structure, check_tree, validate_tree
from .model import (
    ACTION_TYPES,
    FINISHED,
    NODE_TYPES,
    STATUSES,
    ActionType,
    Node,
    NodeType,
    Status,
    tree_json_schema,
)
from .parse import load_tree, parse_tree, save_tree, tree_from_data
from .reconcile import Reconciled, reconcile, same_task
from .render import STATUS_COLORS, render_dot, render_mermaid, render_text
from .semantics import (
    finish_action,
    finish_composite,
    is_done,
    merge_statuses,
    ready_actions,
    replace_subtree,
    settle,
    start,
)

__all__ = [
    "ACTION_TYPES",
    "FINISHED",
    "NODE_TYPES",
    "STATUSES",
    "STATUS_COLORS",
    "ActionType",
    "Node",
    "NodeType",
    "Reconciled",
    "Status",
    "can_run_together",
    "check_structure",
    "check_tree",
    "finish_action",
    "finish_composite",
    "is_done",
    "load_tree",
    "merge_statuses",
    "parse_tree",
    "ready_actions",
    "reconcile",
    "render_dot",
    "render_mermaid",
    "render_text",
    "replace_subtree",
    "same_task",
    "save_tree",
    "settle",
    "start",
    "tree_from_data",
    "tree_json_schema",
    "validate_tree",
]
