"""SUMO's command line for a run: the user's configuration kept, plus what the ego needs.

Paths passed to SUMO are absolute (SUMO resolves relative output paths against the
configuration file's folder, not the current directory).
"""

from __future__ import annotations

from pathlib import Path

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.scenario import (
    SUMO_DEFAULT_SEED,
    SUMO_DEFAULT_STEP_LENGTH_S,
    Scenario,
    sumo_config_options,
)

COLLISION_ACTIONS = ("none", "warn", "teleport", "remove")


def sumo_arguments(
    scenario: Scenario, seed: int, out_dir: Path, fcd_path: Path | None
) -> list[str]:
    """SUMO's command line (without the binary) for a run.

    With a network and routes, the scenario defines the whole run (step length, seed, sublane
    model, no teleports, one thread). With a SUMO configuration, the configuration is kept as
    it is: the step length, lateral resolution and seed are passed only where they differ
    from the configuration's own, and its teleport and thread settings stay. Either way the
    ego gets what it needs: collisions detected but nobody removed or teleported for them,
    the SSM device, and SUMO's console kept quiet (our progress bar and summary line own it).
    """
    # SUMO resolves relative output paths against the configuration's folder, not ours
    out_dir = Path(out_dir).absolute()
    own: dict[str, str] = {}
    if scenario.sumocfg:
        args = ["-c", scenario.sumocfg]
        own = sumo_config_options(Path(scenario.sumocfg))
    else:
        args = ["-n", str(scenario.network)]
        if scenario.routes:
            args += ["-r", ",".join(scenario.routes)]
        if scenario.additional:
            args += ["-a", ",".join(scenario.additional)]

    def differs(name: str, value: float | None, default: float | None) -> bool:
        if value is None:
            return False
        if not scenario.sumocfg:
            return True
        text = own.get(name)
        return value != (default if text is None else float(text))

    ego = scenario.ego.id
    if differs("step-length", scenario.step_length_s, SUMO_DEFAULT_STEP_LENGTH_S):
        args += ["--step-length", repr(scenario.step_length_s)]
    if differs("seed", seed, SUMO_DEFAULT_SEED):
        args += ["--seed", str(seed)]
    if differs("lateral-resolution", scenario.lateral_resolution_m, None):
        args += ["--lateral-resolution", repr(scenario.lateral_resolution_m)]
    args += [
        "--collision.action",
        "warn",
        "--collision.mingap-factor",
        "0",
        "--collision.check-junctions",
        "true",
    ]
    if not scenario.sumocfg:
        args += ["--time-to-teleport", "-1"]
    args += [
        "--device.ssm.explicit",
        ego,
        "--device.ssm.measures",
        "TTC DRAC PET",
        "--device.ssm.file",
        str(out_dir / "ssm.xml"),
        "--no-step-log",
        "true",
        "--no-warnings",
        "true",
        "--duration-log.disable",
        "true",
        # SUMO's console stays quiet whatever the configuration asks for
        "--verbose",
        "false",
        "--print-options",
        "false",
        "--duration-log.statistics",
        "false",
    ]
    if not scenario.sumocfg:
        args += ["--threads", "1"]
    if fcd_path is not None:
        args += ["--fcd-output", str(Path(fcd_path).absolute()), "--precision", "4"]
    extra = list(scenario.sumo_options)
    # An option the user gives replaces ours (SUMO refuses an option set twice).
    given = {o for o in extra if o.startswith("-")}
    kept: list[str] = []
    i = 0
    while i < len(args):
        if args[i] in given and args[i] not in ("-n", "-r", "-a", "-c"):
            i += 2
            continue
        kept.append(args[i])
        i += 1
    args = kept
    if "--collision.action" in extra:
        i = extra.index("--collision.action")
        value = extra[i + 1] if i + 1 < len(extra) else ""
        if value not in COLLISION_ACTIONS:
            raise UserError(
                f"scenario '{scenario.name}': key 'sumo_options': --collision.action {value!r} "
                f"is not allowed; expected one of {', '.join(COLLISION_ACTIONS)}"
            )
    return args + extra


FCD_SUFFIXES = (".xml", ".xml.gz", ".csv", ".parquet")


def check_fcd_path(path: Path) -> None:
    if not str(path).endswith(FCD_SUFFIXES):
        raise UserError(
            f"--fcd: value '{path}' is not allowed; expected a file ending in "
            + ", ".join(FCD_SUFFIXES)
        )
