"""Scripted responses (fixtures): run the whole pipeline offline from a ``reference.yaml``.

Format (human-editable YAML)::

    # Scripted LLM responses (fixtures), served per stage in call order.
    model: reference            # label only: the provider's model is "scripted/reference"
    responses:
      - stage: standardise
        text: |
          Robots 0-2 visit ...
      - stage: tree
        json:                   # instead of text: any YAML value, served as indented JSON text
          idx: 0
          node_type: Sequence
      - stage: code
        text: |
          def execute(state, lib, memory):
              ...

Each stage has its own queue, in file order: ``complete(request)`` serves the next unserved
response of ``request.stage``, whatever the order of the stages in between. When a stage has no
more responses it raises :class:`~lan2cb.errors.ScriptExhausted`.

Code is served unit by unit: a request whose ``meta["units"]`` lists the units it wants
(``[[idx, kind], ...]``, idx None for ``mission_finished``) gets, for each, the first block
(``# node <idx> <kind>``, :mod:`.codeblocks`) of its stage's responses not served yet, in file order,
all in one reply. So one script serves both code modes: a whole-tree call takes the blocks of
several responses, a per-batch call those of one; a response is used up once all its blocks are. Usage is estimated from the
request's messages and the response text (``estimated=True``); latency is 0. Scripted calls cost 0.
"""

from __future__ import annotations

import json
import threading
from collections import deque
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ..errors import Problem, ScriptExhausted, ValidationError
from ..yamltext import read_yaml
from .base import Request, Response
from .codeblocks import code_blocks, join_blocks
from .usage import estimate_usage

__all__ = ["ScriptedProvider", "load_script"]

_ITEM_KEYS = {"stage", "text", "json"}


def _item_text(item: Any, where: str, file: str, problems: list[Problem]) -> tuple[str, str] | None:
    if not isinstance(item, dict):
        problems.append(
            Problem(where, "must be a mapping with 'stage' and 'text' (or 'json')", file)
        )
        return None
    extra = set(item) - _ITEM_KEYS
    if extra:
        problems.append(
            Problem(
                where, f"unknown keys {sorted(map(str, extra))} (allowed: stage, text, json)", file
            )
        )
    stage = item.get("stage")
    if not isinstance(stage, str) or not stage.strip():
        problems.append(Problem(f"{where}.stage", "must be a non-empty string", file))
        return None
    if ("text" in item) == ("json" in item):
        problems.append(Problem(where, "needs exactly one of 'text' and 'json'", file))
        return None
    if "json" in item:
        return stage.strip(), json.dumps(item["json"], indent=2)
    if not isinstance(item["text"], str):
        problems.append(
            Problem(f"{where}.text", "must be a string (use a YAML block: 'text: |')", file)
        )
        return None
    return stage.strip(), item["text"]


def load_script(path: str | Path) -> tuple[str, list[tuple[str, str]]]:
    """Read a ``reference.yaml`` (format in the module docstring).

    Args:
        path: the YAML file.

    Returns:
        ``(label, [(stage, text), ...])``: the ``model`` field (or the file's stem) and the
        responses in file order.

    Raises:
        ValidationError: the file is missing, not YAML, or malformed (one problem per field).

    Example:
        label, responses = load_script("data/missions/A01/reference.yaml")
    """
    file = str(path)
    data = read_yaml(path, what="the script")
    if not isinstance(data, dict) or not isinstance(data.get("responses"), list):
        raise ValidationError([Problem("responses", "the script needs a 'responses' list", file)])
    problems: list[Problem] = []
    extra = set(data) - {"model", "responses"}
    if extra:
        problems.append(
            Problem("", f"unknown keys {sorted(map(str, extra))} (allowed: model, responses)", file)
        )
    label = data.get("model", Path(path).stem)
    if not isinstance(label, str) or not label.strip():
        problems.append(Problem("model", "must be a non-empty string (a label)", file))
        label = Path(path).stem
    responses: list[tuple[str, str]] = []
    for i, item in enumerate(data["responses"]):
        parsed = _item_text(item, f"responses[{i}]", file, problems)
        if parsed is not None:
            responses.append(parsed)
    if problems:
        raise ValidationError(problems)
    return label.strip(), responses


class ScriptedProvider:
    """A provider serving scripted responses per stage, in order (thread-safe).

    Attributes:
        model: ``"scripted/<label>"``.
        served: responses served so far, per stage.

    Example:
        provider = ScriptedProvider("data/missions/A01/reference.yaml")
    """

    def __init__(self, path: str | Path) -> None:
        """Load the script at ``path``.

        Args:
            path: a ``reference.yaml`` (format in the module docstring).

        Raises:
            ValidationError: the file is malformed.

        Example:
            provider = ScriptedProvider(mission_dir / "reference.yaml")
        """
        label, responses = load_script(path)
        self._setup(label, responses)

    def _setup(self, label: str, responses: Iterable[tuple[str, str]]) -> None:
        self.model = label if label.startswith("scripted/") else f"scripted/{label}"
        self._queues: dict[str, deque[str]] = {}
        for stage, text in responses:
            self._queues.setdefault(stage, deque()).append(text)
        self.served: dict[str, int] = {}
        self._lock = threading.Lock()

    @classmethod
    def from_responses(
        cls, responses: Iterable[tuple[str, str]], *, model: str = "test"
    ) -> ScriptedProvider:
        """A scripted provider from ``(stage, text)`` pairs (for tests).

        Args:
            responses: the responses, in order; each stage keeps its own order.
            model: the label (the provider's model is ``"scripted/<model>"``).

        Returns:
            The provider.

        Example:
            p = ScriptedProvider.from_responses([("tree", tree_json), ("code", code)])
        """
        provider = cls.__new__(cls)
        provider._setup(model, [(str(s), str(t)) for s, t in responses])
        return provider

    def __repr__(self) -> str:
        return f"ScriptedProvider(model={self.model!r}, remaining={self.remaining()})"

    def remaining(self, stage: str | None = None) -> int:
        """Responses not served yet, of one stage or of all.

        Args:
            stage: a stage name, or None for all stages.

        Returns:
            The count.

        Example:
            assert provider.remaining() == 0  # the run used the whole script
        """
        with self._lock:
            if stage is not None:
                return len(self._queues.get(stage, ()))
            return sum(len(q) for q in self._queues.values())

    def complete(self, request: Request) -> Response:
        """Serve the next scripted response of ``request.stage``.

        Args:
            request: the request (its messages count as estimated input tokens).

        Returns:
            The response (estimated usage, latency 0).

        Raises:
            ScriptExhausted: the script has no more responses of that stage.

        Example:
            text = provider.complete(Request("code", messages)).text
        """
        with self._lock:
            queue = self._queues.get(request.stage)
            served = self.served.get(request.stage, 0)
            if not queue:
                stages = (
                    ", ".join(f"{s} ({len(q)})" for s, q in self._queues.items() if q) or "none"
                )
                raise ScriptExhausted(
                    f"{self.model}: the script has no more {request.stage!r} responses "
                    f"(served {served}); stages with responses left: {stages}",
                    model=self.model,
                    stage=request.stage,
                )
            wanted = request.meta.get("units")
            text = queue.popleft() if wanted is None else _take_units(queue, wanted)
            self.served[request.stage] = served + 1
        return Response(
            text=text,
            usage=estimate_usage(request, text, self.model),
            latency_s=0.0,
            model=self.model,
            stage=request.stage,
            finish_reason="stop",
        )


def _take_units(queue: deque[str], wanted: list) -> str:
    """A reply of the first unserved block of each wanted ``[idx, kind]`` in ``queue``'s
    responses (file order); those blocks are removed from their responses, and a response left
    without any is dropped (one that never held a block is kept as it is)."""
    entries = [(text, code_blocks(text)) for text in queue]
    taken = []
    used: set[int] = set()
    for node, kind in wanted:
        for i, (_, blocks) in enumerate(entries):
            found = next((b for b in blocks if b.kind == kind and (b.node == node or kind == "mission_finished")), None)  # fmt: skip
            if found is not None:
                blocks.remove(found)
                taken.append(found)
                used.add(i)
                break
    queue.clear()
    for i, (text, blocks) in enumerate(entries):
        if i not in used:
            queue.append(text)
        elif blocks:
            queue.append(join_blocks(blocks))
    return join_blocks(taken)
