"""Messages of a pydantic validation error, one per problem, naming the field, its value and the rule."""

from __future__ import annotations

from collections.abc import Callable

from pydantic import ValidationError

__all__ = ["validation_messages"]


def validation_messages(err: ValidationError, name_loc: Callable[[tuple], str] | None = None) -> list[str]:
    """``"<field> = <value>: <rule>"`` for a field's own check, the validator's lines for a model's check.

    ``name_loc`` turns a pydantic location into the field's name (default: the parts joined by dots; a
    train names list entries by their elements' names).
    """
    out = []
    for e in err.errors():
        loc = name_loc(e["loc"]) if name_loc is not None else ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] in ("value_error", "assertion_error") or not loc:
            out.extend(f"{loc + ': ' if loc else ''}{line}" for line in msg.splitlines())
        else:
            out.append(f"{loc} = {e.get('input')!r}: {msg}")
    return out
