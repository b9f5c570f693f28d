"""`Params`: the base class of every plug-in's parameter schema (public API). Frozen,
unknown keys refused (a typo is an error, not a silent default), numbers finite."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, PositiveFloat, ValidationInfo


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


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
