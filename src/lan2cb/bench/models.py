"""The models file of ``lan2cb bench --models FILE``: several models in one benchmark (one Table I).

One ``--model NAME`` (with ``--base-url URL``) benchmarks one model; a models file benchmarks
several, each on its own server with its own key, and Table I shows them as separate row groups, in
the file's order (``examples/models.yaml``)::

    models:
      - model: openai/gpt-4.1                 # a model spec, as --model takes it
        api_key_env: OPENAI_API_KEY           # the NAME of the variable holding the key
      - model: ollama/qwen2.5-coder:7b        # the preset's URL: http://localhost:11434/v1
      - model: qwen2.5-coder-32b              # any OpenAI-compatible server
        base_url: http://gpu-box:8000/v1
        api_key_env: GPU_BOX_KEY

Each entry has:

``model`` (required)
    A model spec (see :mod:`lan2cb.llm.models`): ``provider/name`` or a bare name with a
    ``base_url``. Each model once (its runs go to the folder ``<model>-<setting>``, ``/`` written
    ``_``); not ``manual`` (bench answers no one by hand) nor ``reference`` (the missions'
    reference responses are what bench replays without ``--model`` or ``--models``).
``base_url`` (optional)
    The server's URL, http or https, without a user name or password; default: the preset's.
``api_key_env`` (optional)
    The NAME of the environment variable holding the key (default: the preset's, e.g.
    ``OPENAI_API_KEY`` for ``openai/``, then ``LAN2CB_API_KEY``). Keys are never written in the
    file: an ``api_key`` field, a value that is not a variable name, or a URL with a password is
    refused, and the refusal never repeats the value.

Every other setting (``--template``, ``--faithful``, ``--code``, ``--runs``) applies to every
model: :func:`bench_configs` gives the configurations, model by model in the file's order.

Every problem of the file is one line naming the file, the entry and the field, e.g.
``models.yaml: models[1].api_key_env: must be the NAME of an environment variable holding the key
(letters, digits, underscores), not the key itself (entry 'ollama/qwen2.5-coder:7b')``; entries are
counted from 0, as in the project's other files.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pydantic
from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..errors import LLMConfigError, Problem, ValidationError, with_field_hints
from ..llm.factory import check_base_url
from ..llm.models import MANUAL, parse_model_spec, resolve_api_key
from ..world.io import problems_from_pydantic, read_yaml
from .runner import Config

__all__ = [
    "ModelEntry",
    "ModelsFile",
    "bench_configs",
    "check_keys",
    "describe_models",
    "load_models",
    "models_from_data",
]

REFERENCE = "reference"
"""The label of the missions' reference responses in Table I (not a model)."""

_ENV_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_KEY_FIELDS = frozenset({"api_key", "apikey", "key", "token", "api_token", "secret", "password"})
"""Unknown fields that look like a key written into the file."""
_NAME_CHARS = 80
"""The longest model name repeated in a problem."""


def _env_name_problem(name: str) -> str | None:
    """Why ``name`` is not the name of an environment variable (the name is never repeated
    unless it is one), or None."""
    if name.startswith("$") and _ENV_NAME.fullmatch(name[1:]):
        return f"write the variable's name without '$': {name[1:]}"
    if not _ENV_NAME.fullmatch(name):
        return (
            "must be the NAME of an environment variable holding the key (letters, digits, "
            "underscores), not the key itself"
        )
    if len(name) >= 32 and any(c.isdigit() for c in name) and any(c.islower() for c in name):
        return "looks like a key, not the NAME of an environment variable holding one"
    return None


def _model_problem(spec: str) -> str | None:
    """Why ``spec`` (stripped) cannot be a benchmarked model, or None."""
    if not spec:
        return "is empty: give a model spec, e.g. openai/gpt-4.1"
    if any(c.isspace() or not c.isprintable() or c == "|" for c in spec):
        return "a model spec has no spaces, control characters or '|'"
    if spec.lower() == MANUAL:
        return "bench answers no one by hand: answer with 'lan2cb run MISSION --model manual'"
    if spec.lower() == REFERENCE:
        return (
            "is not a model: bench replays the missions' reference responses without --model "
            "or --models"
        )
    return None


def _has_password(url: str) -> bool:
    """Whether ``url`` carries a user name or password (``http://user:secret@host``)."""
    try:
        parts = urlsplit(url)
        return parts.username is not None or parts.password is not None
    except ValueError:
        return "@" in url.partition("://")[2].split("/", 1)[0]


class ModelEntry(BaseModel):
    """One model of a models file: its spec, its server and the variable holding its key.

    Example:
        ModelEntry(model="vllm/qwen2.5", base_url="http://gpu:8000/v1", api_key_env="GPU_KEY")
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    model: str = Field(description="A model spec, as --model takes it: openai/gpt-4.1, ...")
    base_url: str | None = Field(None, description="The server's URL (default: the preset's).")
    api_key_env: str | None = Field(
        None, description="NAME of the environment variable holding the key (never the key)."
    )

    @field_validator("model")
    @classmethod
    def _model(cls, value: str) -> str:
        value = value.strip()
        reason = _model_problem(value)
        if reason is not None:
            raise ValueError(reason)
        return value

    @field_validator("base_url")
    @classmethod
    def _base_url(cls, value: str | None) -> str | None:
        if value is None:
            return None
        if _has_password(value):
            raise ValueError(
                "a URL with a user name or password: keys are never written in this file "
                "(name an environment variable in api_key_env)"
            )
        try:
            check_base_url(value, "URL")
        except LLMConfigError as exc:
            raise ValueError(str(exc)) from None
        return value

    @field_validator("api_key_env")
    @classmethod
    def _api_key_env(cls, value: str | None) -> str | None:
        if value is not None:
            reason = _env_name_problem(value)
            if reason is not None:
                raise ValueError(reason)
        return value

    @property
    def folder_key(self) -> str:
        """What two entries must not share: their runs' folder name (``/`` is ``_``), any case."""
        return self.model.replace("/", "_").casefold()


class ModelsFile(BaseModel):
    """A models file: ``models``, a list of at least one :class:`ModelEntry`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    models: list[ModelEntry] = Field(min_length=1)


def _entry_name(data: Any, index: int) -> str | None:
    """The model of entry ``index`` of the raw data, if it is a sound spec (for the problems)."""
    items = data.get("models") if isinstance(data, dict) else None
    item = items[index] if isinstance(items, list) and 0 <= index < len(items) else None
    name = item.get("model") if isinstance(item, dict) else None
    if not isinstance(name, str) or _model_problem(name.strip()) is not None:
        return None
    name = name.strip()
    return name if len(name) <= _NAME_CHARS else name[: _NAME_CHARS - 3] + "..."


def _readable(problems: list[Problem], data: Any) -> list[Problem]:
    """The pydantic problems of a models file, as its readers should see them: a key-like
    unknown field says where keys go, an ``api_key_env`` problem never repeats its value, and each
    problem of an entry names the entry's model."""
    out = []
    entry_fields, file_fields = ModelEntry.model_fields, ModelsFile.model_fields
    hinted = [
        with_field_hints([p], entry_fields if p.path.startswith("models[") else file_fields)[0]
        for p in problems
    ]
    for p in hinted:
        reason, path = p.reason, p.path
        reason = reason.replace(
            "must be a valid dictionary or instance of ModelEntry",
            "must be a mapping with model (and base_url, api_key_env)",
        )
        if reason.startswith("List should have at least 1 item"):
            reason = "needs at least one entry {model, base_url, api_key_env}"
        match = re.fullmatch(r"models\[(\d+)\](?:\.(\w+))?", path)
        field = match.group(2) if match else None
        if field is not None and field.lower() in _KEY_FIELDS and reason.startswith("unknown"):
            reason = (
                "unknown field: keys are never written in this file; put the key in an "
                "environment variable and write its NAME in api_key_env"
            )
        elif field == "api_key_env" or not reason.startswith("must be a valid"):
            # the value may be a key (api_key_env, a URL's password): never repeat it; the other
            # reasons of this file's checks name what is wrong without it
            reason = reason.partition(" (got ")[0]
        name = _entry_name(data, int(match.group(1))) if match else None
        if name is not None and field != "model":
            reason += f" (entry {name!r})"
        out.append(Problem(path, reason, p.file))
    return out


def _entry_problems(
    entries: Sequence[tuple[int, ModelEntry]], env: Mapping[str, str] | None
) -> list[Problem]:
    """The problems of the sound entries (with their index): a model twice, a spec no provider
    takes."""
    problems = []
    seen: dict[str, int] = {}
    for i, entry in entries:
        first = seen.setdefault(entry.folder_key, i)
        if first != i:
            problems.append(
                Problem(
                    f"models[{i}].model",
                    f"{entry.model!r} is also models[{first}] (each model once: its runs go to "
                    f"the folder {entry.model.replace('/', '_')}-...)",
                )
            )
            continue
        try:
            parse_model_spec(
                entry.model, base_url=entry.base_url, api_key_env=entry.api_key_env, env=env
            )
        except LLMConfigError as exc:
            reason = str(exc).replace("pass --base-url", "give a base_url")
            problems.append(Problem(f"models[{i}].model", reason.replace("--base-url", "base_url")))
    return problems


def _sound_entries(data: dict[str, Any]) -> list[tuple[int, ModelEntry]]:
    """The entries of a models file that are sound on their own, with their index."""
    items = data.get("models")
    sound = []
    for i, item in enumerate(items if isinstance(items, list) else []):
        try:
            sound.append((i, ModelEntry.model_validate(item)))
        except pydantic.ValidationError:
            continue
    return sound


def _entry_index(problem: Problem) -> int:
    match = re.match(r"models\[(\d+)\]", problem.path)
    return int(match.group(1)) if match else -1


def models_from_data(data: Any, env: Mapping[str, str] | None = None) -> list[ModelEntry]:
    """Validate a models file's data (as read from YAML) into its entries, in order.

    Args:
        data: the file's data: a mapping with ``models``, a list of entries.
        env: the environment the specs are read with (``LAN2CB_BASE_URL``, an Azure endpoint);
            ``os.environ`` when None.

    Returns:
        The entries, in the file's order.

    Raises:
        ValidationError: every problem, one line each naming the entry and the field.

    Example:
        models = models_from_data({"models": [{"model": "ollama/llama3.1"}]})
    """
    if not isinstance(data, dict):
        raise ValidationError(
            [
                Problem(
                    "", "expected a mapping with 'models', a list of {model, base_url, api_key_env}"
                )
            ]
        )
    try:
        parsed = ModelsFile.model_validate(data)
    except pydantic.ValidationError as err:
        problems = _readable(problems_from_pydantic(err), data)
        problems += _entry_problems(_sound_entries(data), env)
        raise ValidationError(sorted(problems, key=_entry_index)) from None
    problems = _entry_problems(list(enumerate(parsed.models)), env)
    if problems:
        raise ValidationError(problems)
    return list(parsed.models)


def load_models(path: str | Path, env: Mapping[str, str] | None = None) -> list[ModelEntry]:
    """Load and validate a models file (YAML, through the bounded loader of
    :mod:`lan2cb.yamltext`).

    Args:
        path: the models file.
        env: the environment the specs are read with; ``os.environ`` when None.

    Returns:
        The entries, in the file's order.

    Raises:
        ValidationError: every problem, one line each naming the file, the entry and the field
            (a YAML syntax error names the line and column).

    Example:
        models = load_models("examples/models.yaml")
    """
    p = Path(path)
    data = read_yaml(p, what="the models file")
    try:
        return models_from_data(data, env)
    except ValidationError as err:
        raise err.with_file(str(p)) from None


def check_keys(
    models: Sequence[ModelEntry], *, file: str = "", env: Mapping[str, str] | None = None
) -> None:
    """Refuse, before any run, the models whose key variable is not set (each run would fail).

    Args:
        models: the entries.
        file: the models file, for the problems.
        env: the environment; ``os.environ`` when None.

    Raises:
        ValidationError: one line per model without its key, naming the variables to set.

    Example:
        check_keys(load_models("models.yaml"), file="models.yaml")
    """
    problems = []
    for i, entry in enumerate(models):
        try:
            spec = parse_model_spec(
                entry.model, base_url=entry.base_url, api_key_env=entry.api_key_env, env=env
            )
            resolve_api_key(spec, env)
        except LLMConfigError as exc:
            problems.append(Problem(f"models[{i}]", str(exc), file))
    if problems:
        raise ValidationError(problems)


def _config(entry: ModelEntry | None, template: bool, faithful: bool, code: str) -> Config:
    if entry is None:
        return Config(None, template, faithful, None, code)
    return Config(entry.model, template, faithful, entry.base_url, code, entry.api_key_env)


def bench_configs(
    models: Sequence[ModelEntry] | None,
    templates: Iterable[bool],
    faithfuls: Iterable[bool],
    codes: Iterable[str],
) -> list[Config]:
    """The configurations a bench runs: model by model (in the given order), then each template
    setting, each faithful setting and each code mode, as ``lan2cb bench`` orders them.

    Args:
        models: the models; None or empty: the missions' reference responses (no model).
        templates: the ``--template`` settings (``(True, False)`` for both).
        faithfuls: the ``--faithful`` settings.
        codes: the code modes (``"tree"``, ``"ready"``).

    Returns:
        One :class:`~lan2cb.bench.runner.Config` per model and setting.

    Example:
        configs = bench_configs(load_models("models.yaml"), (True, False), (False,), ("tree",))
    """
    settings = [(t, f, c) for t in templates for f in faithfuls for c in codes]
    chosen: list[ModelEntry | None] = list(models) if models else [None]
    return [_config(entry, t, f, c) for entry in chosen for t, f, c in settings]


def describe_models(models: Sequence[ModelEntry] | None) -> str:
    """The models of a bench in words, for its first line and its title: ``openai/gpt-4.1``,
    ``2 models (openai/gpt-4.1, ollama/llama3.1)``; the reference responses without models."""
    if not models:
        return "the reference responses (fixtures, not a model's score)"
    if len(models) == 1:
        return models[0].model
    return f"{len(models)} models ({', '.join(m.model for m in models)})"
