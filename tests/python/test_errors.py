"""One error class for bad input (quav_harness.common.errors.InputError): every kind of file's
error derives from it under its own name, and the command line prints it as one line, exit 2."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from quav_harness import cli
from quav_harness.common.cli_args import EXIT_USAGE
from quav_harness.common.errors import InputError
from quav_harness.common.toml_files import TomlFileError
from quav_harness.scenario.files import load_partial, load_scenario
from quav_harness.scenario.schema import ScenarioError
from quav_harness.scenario.vehicle import VehicleError
from quav_harness.tune.flights import TuneError
from quav_harness.tune.objective import ObjectiveError, load_objective
from quav_harness.tune.space import SpaceError, load_space

CLASSES = (TomlFileError, ScenarioError, VehicleError, TuneError, ObjectiveError, SpaceError)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_bad_input_class_is_an_input_error_and_keeps_its_name(cls: type[Exception]) -> None:
    # GIVEN the error classes users may already catch
    # THEN each is still a ValueError under its old name, and an InputError
    assert issubclass(cls, InputError) and issubclass(cls, ValueError)
    assert cls.__module__.startswith("quav_harness.") and cls.__name__.endswith("Error")


def test_the_one_line_names_the_file_the_field_and_what_is_allowed() -> None:
    # GIVEN a bad value with its file, its key and the allowed range
    err = InputError("must be positive", source="obj.toml", field="targets.pos_m", allowed="(0, inf)")
    # THEN str() is one line in the order file: field: message (allowed: ...)
    assert str(err) == "obj.toml: targets.pos_m: must be positive (allowed: (0, inf))"
    assert (err.source, err.field, err.allowed, err.message) == ("obj.toml", "targets.pos_m", "(0, inf)",
                                                                 "must be positive")
    # AND a part the message already says is not repeated, an empty part is left out
    assert str(InputError("targets.pos_m = -1 is outside (0, inf)", field="targets.pos_m", allowed="(0, inf)")) \
        == "targets.pos_m = -1 is outside (0, inf)"
    assert str(InputError("no such file")) == "no such file"


def test_scenario_and_vehicle_errors_keep_their_messages_and_fields() -> None:
    # GIVEN the two classes with a field argument first (their old signatures)
    # THEN ScenarioError prefixes the field unless the message names it; VehicleError never does
    assert str(ScenarioError("mass.m0", "must be > 0")) == "mass.m0: must be > 0"
    assert str(ScenarioError("mass.m0", "mass.m0 = -1 is outside (0, inf)")) == "mass.m0 = -1 is outside (0, inf)"
    assert ScenarioError("mass.m0", "x").field == "mass.m0"
    v = VehicleError("vehicle.inertia", "the principal moments violate the triangle inequality")
    assert str(v) == "the principal moments violate the triangle inequality" and v.field == "vehicle.inertia"


def test_a_broken_toml_file_is_each_readers_own_class_and_an_input_error(tmp_path: Path) -> None:
    # GIVEN one malformed TOML file
    bad = tmp_path / "broken.toml"
    bad.write_text("x = [\n")
    # WHEN each reader reads it
    # THEN each raises its own class, an InputError, with the reader's one line naming the file
    for read, cls in ((load_scenario, ScenarioError), (load_partial, ScenarioError),
                      (load_objective, ObjectiveError), (load_space, SpaceError)):
        with pytest.raises(cls) as info:
            read(bad)
        assert isinstance(info.value, InputError)
        assert str(info.value).startswith(f"{bad}: TOML syntax error") and "\n" not in str(info.value)


@pytest.mark.parametrize("exc", [
    VehicleError("vehicle.mass", "vehicle.mass = -1 is outside the allowed range (0, inf)"),
    ObjectiveError("obj.toml: unknown table [x]; allowed: [targets]"),
    SpaceError("space.toml: [asmc.c1] must be a table with low/high/log or fixed"),
    TuneError("--sigma0 is the CMA-ES initial step: it cannot go with --sampler tpe"),
    TomlFileError("cannot read preset file 'p.toml': No such file or directory"),
], ids=lambda e: type(e).__name__)
def test_the_command_line_prints_any_input_error_as_one_line_with_exit_2(
        exc: InputError, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # GIVEN a command that meets bad input it does not catch itself
    from quav_harness.studies import margins

    def run(_args: Any) -> int:
        raise exc

    monkeypatch.setattr(margins, "run", run)
    # WHEN it runs from the command line
    rc = cli.main(["margins"])
    # THEN one line on stderr, exit status 2, no traceback
    err = capsys.readouterr().err
    assert rc == EXIT_USAGE
    assert err == f"quav-harness: error: {exc}\n"
