"""Running the mission of a run folder again (``lan2cb run RUN_DIR``).

A run folder is self-contained: ``mission.yaml`` holds the mission with its world inline, and
``result.json`` (and the session's ``config`` event) record how it was run: the model, the
template and faithful switches, the repairs, whether it ran a hand-written plan, and ``source``,
the mission's folder, where its ``reference.yaml``, ``oracle.py`` and ``plan/`` are. A re-run uses
those, with any option given on the command line taking precedence. When the source folder is
gone, the recorded ``mission.yaml`` is run with whatever is available (a model given or
configured), without reference responses or an oracle, and the notes say so.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import Problem, ValidationError
from .folder import RunFiles, is_run_folder
from .session import read_session


@dataclass
class Rerun:
    """How to run a run folder's mission again.

    Attributes:
        run_dir: the recorded run folder.
        mission_file: its ``mission.yaml`` (the mission, world inline).
        source: the mission's folder, when it still exists (reference, oracle, plan).
        recorded_source: the source recorded, existing or not (None: not recorded).
        model: the model to use when none is given (None: the reference responses, or the
            configured model when the source is gone).
        plan: the recorded run ran the hand-written plan.
        template, faithful, code, max_repairs: the recorded pipeline options (``code``: when
            code was written, ``"ready"`` for runs recorded before the whole-tree mode).
        notes: lines to show (where the mission comes from, what is missing).
    """

    run_dir: Path
    mission_file: Path
    source: Path | None
    recorded_source: str | None
    model: str | None
    plan: bool
    template: bool = True
    faithful: bool = False
    code: str = "tree"
    max_repairs: int = 2
    notes: list[str] = field(default_factory=list)

    def pick_model(self, given: str | None, configured: str | None) -> str | None:
        """The model of the re-run: the one given on the command line, else the recorded one,
        else (reference responses recorded but the source is gone) the configured one."""
        if given:
            return given
        if self.model is not None:
            return self.model
        return configured if self.source is None else None


def _recorded_model(label: Any) -> str | None:
    """The model spec to run again for a recorded label (None: the reference responses)."""
    if not isinstance(label, str) or not label:
        return None
    if label.startswith("replay/"):  # a replay of a run: run what that run used
        label = label[len("replay/") :]
    if label.startswith("scripted/"):
        return None
    return label


def load_rerun(run_dir: str | Path) -> Rerun:
    """How to run the mission of the run folder ``run_dir`` again.

    Raises:
        ValidationError: ``run_dir`` is not a run folder (``session.jsonl``, ``result.json`` and
            ``mission.yaml``), or its ``result.json`` is not readable.
    """
    files = RunFiles(Path(run_dir))
    if not is_run_folder(files.root):
        raise ValidationError(
            [
                Problem(
                    "", "not a run folder (session.jsonl, result.json, mission.yaml)", str(run_dir)
                )
            ]
        )
    try:
        record = json.loads(files.result.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValidationError(
            [Problem("", f"result.json is not readable: {exc}", str(files.result))]
        ) from None
    config = next((e for e in read_session(files.session) if e.get("event") == "config"), {})
    recorded = record.get("source") or config.get("source")
    source = Path(recorded) if recorded and (Path(recorded) / "mission.yaml").is_file() else None
    plan = config.get("mode") == "plan"
    rerun = Rerun(
        run_dir=files.root,
        mission_file=files.mission,
        source=source,
        recorded_source=recorded,
        model=None if plan else _recorded_model(record.get("model") or config.get("model")),
        plan=plan,
        template=bool(config.get("template", record.get("template", True))),
        faithful=bool(config.get("faithful", record.get("faithful", False))),
        code=str(config.get("code", record.get("code", "ready"))),
        max_repairs=int(config.get("max_repairs", 2)),
    )
    how = "its hand-written plan" if plan else (rerun.model or "its reference responses")
    if source is not None:
        rerun.notes.append(f"running the mission of run folder {files.root} again ({how}), "
                           f"from its source {source}")  # fmt: skip
    else:
        gone = f"its source {recorded} is gone" if recorded else "it does not record its source"
        rerun.notes.append(
            f"running the mission of run folder {files.root} again from its mission.yaml: {gone}, "
            "so there is no reference.yaml, oracle.py or plan/ to use"
        )
    return rerun
