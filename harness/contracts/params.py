"""`Params`: the base class of every plug-in's parameter schema (public API). Frozen,
unknown keys refused (a typo is an error, not a silent default), numbers finite."""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, PositiveFloat, ValidationInfo, field_validator


def _numeric(annotation) -> bool:
    """Whether a field of this type takes numbers only (int or float, optional or not)."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _numeric(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        kinds = [a for a in typing.get_args(annotation) if a is not type(None)]
        return bool(kinds) and all(_numeric(a) for a in kinds)
    return annotation in (int, float)


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_a_number(cls, value, info: ValidationInfo):
        """`true` is not 1 s: a number field refuses a boolean (pydantic would take it as 1)."""
        if isinstance(value, bool) and _numeric(cls.model_fields[info.field_name].annotation):
            raise ValueError("must be a number, not a boolean")
        return value


def added(default, **field_kwargs):
    """A parameter added to a released plug-in: while it holds `default`, it is left out of
    the parameters that key stored results (`validation.validate_params`), so that episodes
    and models stored before it existed are reused; set to anything else, it keys them.
    Use it only where the default acts as the plug-in did without the parameter."""
    from pydantic import Field

    extra = dict(field_kwargs.pop("json_schema_extra", None) or {}, keyed_when_set=True)
    return Field(default, json_schema_extra=extra, **field_kwargs)


def keyed(model: type[BaseModel], dumped: dict) -> dict:
    """`dumped` (a validated dump of `model`) without the `added` parameters that hold
    their default."""
    out = dict(dumped)
    for name, field in model.model_fields.items():
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        key = field.alias or name
        if extra.get("keyed_when_set") and key in out and out[key] == _as_json(field):
            out.pop(key)
    return out


def _as_json(field):
    from pydantic import TypeAdapter

    try:
        return TypeAdapter(field.annotation).dump_python(field.default, mode="json")
    except Exception:  # noqa: BLE001: a default pydantic cannot dump is compared as it is
        return field.default


class NoParams(Params):
    """The schema of a plug-in that takes no parameters."""


def _ordered(value: tuple) -> tuple:
    if value[0] > value[1]:
        raise ValueError(f"must be [low, high] with low <= high (got {list(value)})")
    return value


# a range of positive values [low, high] to draw from
Range = Annotated[tuple[PositiveFloat, PositiveFloat], AfterValidator(_ordered)]


def check_min_max(low: int, high: int, low_name: str, high_name: str) -> None:
    """For a model validator: `low_name` must not exceed `high_name`."""
    if low > high:
        raise ValueError(f"{low_name} ({low}) must not exceed {high_name} ({high})")


def _input_path(value: str, info: ValidationInfo) -> str:
    """An existing file or folder; a relative path is taken from the suite file's folder
    (the validation context's `base_dir`), else from the working directory. Stored absolute,
    so that every worker process, in any working directory, reads the same file."""
    if not value:
        raise ValueError("must name a file or folder")
    path = Path(value).expanduser()
    base = (info.context or {}).get("base_dir") if info is not None else None
    if not path.is_absolute():
        path = Path(base) / path if base else Path.cwd() / path
    if not path.exists():
        raise ValueError(f"no such file or folder: {path}")
    return str(path.resolve())


# a path to an input file or folder (resolved from the suite file's folder, must exist)
InputPath = Annotated[str, AfterValidator(_input_path)]
