"""The one check of a value against a ``Literal`` type, for every config's ``__post_init__``.

A config field typed ``Literal["a", "b"]`` lists its choices once, in the type; this
reads them from there, so a message and the allowed values can never drift apart.
"""

from __future__ import annotations

from typing import Any, get_args


def choices_of(kind: Any) -> tuple[Any, ...]:
    """The allowed values of a ``Literal`` type, in declaration order."""
    allowed = get_args(kind)
    if not allowed:
        raise TypeError(f"{kind!r} is not a Literal type")
    return allowed


def check_choice(name: str, value: object, kind: Any) -> None:
    """Refuse ``value`` unless it is one of ``kind``'s choices; the message names ``name``."""
    allowed = choices_of(kind)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
