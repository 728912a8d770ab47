"""Redaction speed on a 1 MB reply: prints
``case=<name> ms=<new> plain_ms=<plain> ratio=<new/plain> replace_ms=<str.replace only>``.

``plain`` is redaction as it was before escaped forms were searched (each secret replaced in
clear, then the bearer and ``sk-`` patterns); ``new`` is :func:`lan2cb.llm.redact.redact`, which
also finds the secrets JSON-, Python-, URL- and HTML-escaped, in any mixture; ``replace`` is only
the clear-text replacement of the secrets (the least any redaction costs), for scale.

Cases (two secrets, as a run usually has: the API key and a proxy token):
- ``prose_no_hint``: 1 MB of reply prose without a backslash, ``%`` or ``&`` (the fast path: one
  substring scan per secret and three for the escape characters).
- ``code_with_escapes``: 1 MB of Python code replies with ``\\n`` escapes, ``%`` formatting and
  ``&`` (the regex runs over the whole text).
- ``code_with_keys``: the same with the key planted 100 times in clear and escaped forms.

Each figure is the best of 5 runs. Run: ``.venv/bin/python bench/redact_speed.py``.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable

from lan2cb.llm.redact import REDACTED, redact, secret_pattern

SECRETS = ("sk-test-PLANTED-1234567890", "tok_PLANTED_abcdefghij")
SIZE = 1_000_000
_BEARER = re.compile(r"(?i)\b(bearer)\s+[A-Za-z0-9._~+/=-]{8,}")
_SK = re.compile(r"\bsk-[A-Za-z0-9_*-]{6,}")

PROSE = (
    "Robots 0 and 1 visit the centres of regions 0 (charging pad A) and 1 (charging pad B), one "
    "pad each, with the allocation of least total distance, paths around obstacles 0 and 1, "
    "until each pad has one of them within 0.1 m of its centre; speed 0.8 m/s, sensing 2 m.\n"
)
CODE = (
    "def execute(state, lib, memory):\n"
    '    """Drive to the pads; 100% of the robots & none left behind."""\n'
    '    note = "pad\\tA\\nrobot %d" % 3\n'
    "    ids = [0, 1] if state.time > 1.0 and memory.get('ok') else [2]\n"
    "    return {rid: lib.commands.go_to((5.0, 4.0), speed=0.5) for rid in ids}\n"
)


def plain(text: str, secrets: Iterable[str]) -> str:
    """Redaction in clear only (the version before escaped forms)."""
    for s in sorted({s for s in secrets if len(s) >= 8}, key=len, reverse=True):
        text = text.replace(s, REDACTED)
    text = _BEARER.sub(lambda m: f"{m.group(1)} {REDACTED}", text)
    return _SK.sub(REDACTED, text)


def replace_only(text: str, secrets: Iterable[str]) -> str:
    """Only the secrets in clear replaced (no patterns, no escaped forms)."""
    for s in secrets:
        text = text.replace(s, REDACTED)
    return text


def forms(key: str) -> list[str]:
    """The key in clear, JSON-escaped, Python-escaped, URL-encoded, HTML and mixed."""
    return [
        key,
        "\\u0073" + key[1:],
        "".join(f"\\x{ord(c):02x}" for c in key),
        "".join(f"%{ord(c):02X}" for c in key),
        "".join(f"&#{ord(c)};" for c in key),
        "".join(f"\\u{ord(c):04x}" if i % 2 else c for i, c in enumerate(key)),
    ]


def filled(unit: str, size: int) -> str:
    return (unit * (size // len(unit) + 1))[:size]


def best_ms(fn: Callable[[str, Iterable[str]], str], text: str) -> float:
    times = []
    for _ in range(5):
        start = time.perf_counter()
        fn(text, SECRETS)
        times.append(time.perf_counter() - start)
    return 1000 * min(times)


def main() -> None:
    secret_pattern(SECRETS)  # compiled once per secret set (cached); not part of a call's cost
    planted = filled(CODE, SIZE)
    step = len(planted) // 100
    pieces = [planted[i * step : (i + 1) * step] for i in range(100)]
    keys = forms(SECRETS[0])
    with_keys = "".join(p + " " + keys[i % len(keys)] + " " for i, p in enumerate(pieces))
    cases = {
        "prose_no_hint": filled(PROSE, SIZE),
        "code_with_escapes": planted,
        "code_with_keys": with_keys,
    }
    for name, text in cases.items():
        assert SECRETS[0] not in redact(text, SECRETS)
        new, old, least = best_ms(redact, text), best_ms(plain, text), best_ms(replace_only, text)
        print(f"case={name} ms={new:.2f} plain_ms={old:.2f} ratio={new / old:.2f} "
              f"replace_ms={least:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
