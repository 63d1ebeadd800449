"""Command scripts for the walking generator: when to push which stick, as JSON or CSV.

A script is a list of commands, each held from its time ``t`` (s) until the next one's:

- sticks, the joypad's convention (``joypad.WalkCommand``: x right, y down, each in [-1, 1]):
  ``{"t": 0, "motion": [0, -1], "facing": [0, 0]}`` (``facing`` optional);
- or a desired planar velocity (forward, left; m/s, the robot's frame, each within 2 m/s) and a facing (deg, to the
  left of the present one, within 90): ``{"t": 5, "velocity": [0.3, 0.0], "facing_deg": 10}``.

JSON: ``{"commands": [...]}`` or the bare list. CSV: a header row, then one command per line, with the columns
``t,motion_x,motion_y[,facing_x,facing_y]`` or ``t,velocity_forward,velocity_left[,facing_deg]``. Times must be
finite and increasing, from 0 (a script that starts later stands until its first command). Errors name the
command's index or the CSV line and the field; unknown keys and columns are errors, not ignored.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hub.errors import InputError, SourceFormatError
from model_zoo.mann.joypad import WalkCommand, sticks_from_velocity

__all__ = ["Command", "CommandScript", "read_script", "parse_script", "commands_at", "MAX_SECONDS"]

MAX_SECONDS = 3600.0
Stick = Annotated[
    list[Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)]], Field(min_length=2, max_length=2)
]
Speed = Annotated[float, Field(ge=-2.0, le=2.0, allow_inf_nan=False)]


class Command(BaseModel):
    """One command of a script (module docstring): ``motion`` (and ``facing``) sticks, or ``velocity`` (and
    ``facing_deg``)."""

    model_config = ConfigDict(extra="forbid")
    t: float = Field(ge=0.0, le=MAX_SECONDS, allow_inf_nan=False, description="from this time on (s)")
    motion: Stick | None = Field(None, description="the motion stick [x right, y down] (forward: [0, -1])")
    facing: Stick | None = Field(None, description="the facing stick [x right, y down] (idle: straight ahead)")
    velocity: Annotated[list[Speed], Field(min_length=2, max_length=2)] | None = Field(
        None, description="desired planar velocity [forward, left] m/s (instead of the sticks)"
    )
    facing_deg: float | None = Field(
        None, ge=-90.0, le=90.0, allow_inf_nan=False, description="with velocity: facing to the left (deg)"
    )

    @model_validator(mode="after")
    def _one_form(self) -> Command:
        sticks, velocity = self.motion is not None or self.facing is not None, self.velocity is not None
        if sticks == velocity:
            raise ValueError("give either motion (and facing) sticks or a velocity (and facing_deg)")
        if self.facing_deg is not None and not velocity:
            raise ValueError("facing_deg goes with velocity; with sticks use facing")
        return self

    def walk_command(self) -> WalkCommand:
        if self.velocity is not None:
            return sticks_from_velocity(tuple(self.velocity), self.facing_deg or 0.0)
        return WalkCommand(tuple(self.motion or (0.0, 0.0)), tuple(self.facing or (0.0, 0.0)))


class CommandScript(BaseModel):
    model_config = ConfigDict(extra="forbid")
    commands: list[Command] = Field(min_length=1, max_length=10_000)

    @model_validator(mode="after")
    def _increasing(self) -> CommandScript:
        times = [c.t for c in self.commands]
        bad = next((i for i in range(1, len(times)) if times[i] <= times[i - 1]), None)
        if bad is not None:
            raise ValueError(f"commands[{bad}].t: times must increase ({times[bad - 1]} then {times[bad]})")
        return self


def _from_validation(exc: ValidationError, path: Path | None) -> InputError:
    first = exc.errors()[0]
    where = ".".join(str(p) for p in first["loc"]) or "the script"
    message = f"{where}: {first['msg']}"
    return SourceFormatError(message, path=path) if path is not None else InputError(message)


CSV_COLUMNS = (
    ("t", "motion_x", "motion_y", "facing_x", "facing_y"),
    ("t", "velocity_forward", "velocity_left", "facing_deg"),
)


def _csv_commands(text: str, path: Path | None) -> list[dict]:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise SourceFormatError("an empty command script", path=path)
    header = [h.strip() for h in rows[0]]
    form = next((c for c in CSV_COLUMNS if header == list(c[: len(header)]) and len(header) >= 3), None)
    if form is None:
        raise SourceFormatError(
            f"the header must be {','.join(CSV_COLUMNS[0])} or {','.join(CSV_COLUMNS[1])} (the last columns optional), "
            f"got {','.join(header)}",
            path=path,
            line=1,
        )
    out = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(v.strip() for v in row):
            continue
        if len(row) != len(header):
            raise SourceFormatError(f"{len(row)} values for {len(header)} columns", path=path, line=line)
        try:
            values = {h: float(v) for h, v in zip(header, row)}
        except ValueError:
            raise SourceFormatError(f"not a number in {row}", path=path, line=line) from None
        bad = [h for h, v in values.items() if not math.isfinite(v)]
        if bad:
            raise SourceFormatError("not a finite number", path=path, line=line, field=bad[0])
        if form is CSV_COLUMNS[0]:
            c = {"t": values["t"], "motion": [values["motion_x"], values["motion_y"]]}
            if "facing_x" in values and "facing_y" in values:
                c["facing"] = [values["facing_x"], values["facing_y"]]
        else:
            c = {"t": values["t"], "velocity": [values["velocity_forward"], values["velocity_left"]]}
            if "facing_deg" in values:
                c["facing_deg"] = values["facing_deg"]
        out.append(c)
    return out


def parse_script(text: str, *, csv_format: bool = False, path: Path | None = None) -> CommandScript:
    """A command script from JSON (or CSV) text; an ``InputError`` naming the command and field otherwise."""
    if csv_format:
        raw = {"commands": _csv_commands(text, path)}
    else:
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SourceFormatError(f"not JSON: {exc.msg}", path=path, line=exc.lineno) from None
        if isinstance(raw, list):
            raw = {"commands": raw}
    try:
        return CommandScript.model_validate(raw)
    except ValidationError as exc:
        raise _from_validation(exc, path) from None


def read_script(path: Path) -> CommandScript:
    path = Path(path)
    if path.suffix.lower() not in (".json", ".csv"):
        raise InputError(f"{path}: a command script is .json or .csv")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise SourceFormatError(f"cannot read the command script ({exc})", path=path) from None
    return parse_script(text, csv_format=path.suffix.lower() == ".csv", path=path)


def commands_at(script: CommandScript, times: np.ndarray) -> list[WalkCommand]:
    """The command in force at each time (standing still before the first one)."""
    starts = np.array([c.t for c in script.commands])
    held = [c.walk_command() for c in script.commands]
    index = np.searchsorted(starts, times, side="right") - 1
    return [held[i] if i >= 0 else WalkCommand() for i in index]
