"""Reading a fitted model of a preset file back: the one check of its fields (:class:`~mvreach.planning.
posture_model.PostureModel`, :class:`~mvreach.planning.natural_duration.DurationModel`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

__all__ = ["model_from_dict"]

Model = TypeVar("Model")


def model_from_dict(
    build: Callable[..., Model], data: object, source: str, what: str, form: str, required: Sequence[str]
) -> Model:
    """``build(**fields, provenance=...)`` from the dict of a preset file's model entry.

    Parameters
    ----------
    build : callable
        The model's class (a frozen dataclass checking its own values).
    data : object
        The entry as read from JSON.
    source : str
        Where it was read, to start every message with (e.g. ``"shipped preset 'human': posture"``).
    what : str
        The kind of model, for the messages (e.g. ``"posture model"``).
    form : str
        The value the optional ``"form"`` field must have (the model's form and version).
    required : sequence of str
        The fields that must be there; ``"form"`` and ``"provenance"`` may be, nothing else.

    Raises
    ------
    ValueError
        Naming ``source`` and the field: not an object, an unknown or missing field, another form, a bad value.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: a {what} must be a JSON object, got {type(data).__name__}")
    known = {*required, "form", "provenance"}
    unknown = sorted(repr(key) for key in data if key not in known)  # repr: keys of any type sort
    if unknown:
        raise ValueError(f"{source}: unknown field {unknown[0]} (known: {', '.join(sorted(known))})")
    if data.get("form", form) != form:
        raise ValueError(f"{source}: field 'form' must be {form!r}, got {data['form']!r}")
    missing = [name for name in required if name not in data]
    if missing:
        raise ValueError(f"{source}: missing field {missing[0]!r}")
    fields: dict[str, Any] = {name: data[name] for name in required}
    try:
        return build(**fields, provenance=data.get("provenance", {}))
    except (ValueError, TypeError) as error:  # a bad value or a wrong type: either way a malformed entry
        raise ValueError(f"{source}: field {error}") from None
