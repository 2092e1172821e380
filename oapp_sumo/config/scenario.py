"""Scenario files: what to simulate (documented in ``docs/scenario-format.md``).

A scenario YAML names SUMO inputs (a network and route files, or a ``.sumocfg``; paths relative
to the YAML file), the step length, duration, seed, the ego and its planner, the sensor,
scripted events and extra SUMO options. :func:`load_scenario` validates it strictly.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

from oapp_sumo.config.loader import (
    UserError,
    build_dataclass,
    load_yaml,
    parse_yaml,
    read_text,
    resolve_file,
)
from oapp_sumo.config.names import check_name, safe_name
from oapp_sumo.core.checks import check_fields, in_range, nonnegative, positive

#: SUMO counts time in whole milliseconds: a step length is a multiple of this [s]
SUMO_TIME_RESOLUTION_S = 0.001
#: the largest ``--seed`` SUMO accepts (a signed 32-bit integer)
SUMO_MAX_SEED = 2**31 - 1
#: [m] the largest sensor mounting offset from the CoG and the longest sensor range that
#: make sense on a road vehicle (a 1e300 m mount is a typing slip, not a sensor)
MAX_MOUNT_OFFSET_M = 20.0
MAX_SENSOR_RANGE_M = 2000.0
#: [m/s] the highest speed an event may set (540 km/h, far above any road vehicle's)
MAX_EVENT_SPEED_MPS = 150.0
#: [m] the largest lateral offset of a lane change's end from its lane's centre
MAX_LATERAL_OFFSET_M = 10.0
#: [m] how far the ego's centre may be beyond the outer edge of the drivable lanes before the
#: run ends with ``end_reason: left_road`` (half a car width: the car is then mostly off the
#: road); also the distance at which ``summary.json`` records ``left_road_at_s``
DEFAULT_OFF_ROAD_END_M = 0.9
#: [m] the largest ``ego.off_road_end_m`` (a kilometre off the road is a typing slip; null
#: says "never")
MAX_OFF_ROAD_END_M = 1000.0


def check_step_length(name: str, step_s: float) -> None:
    """A step length SUMO can take: (0, 1] s and a whole number of milliseconds."""
    if not 0.0 < step_s <= 1.0:
        raise ValueError(f"{name} must be in (0, 1] s, got {step_s!r}")
    ms = step_s / SUMO_TIME_RESOLUTION_S
    if abs(ms - round(ms)) > 1e-6:
        raise ValueError(
            f"{name} must be a whole number of milliseconds (SUMO's time resolution is "
            f"{SUMO_TIME_RESOLUTION_S:g} s), got {step_s!r}"
        )


def check_seed(name: str, seed: int) -> None:
    """A seed SUMO can take: 0 ... 2**31 - 1."""
    if not 0 <= seed <= SUMO_MAX_SEED:
        raise ValueError(f"{name} must be in [0, {SUMO_MAX_SEED}] (SUMO's --seed), got {seed!r}")


@dataclass(frozen=True)
class SensorConfig:
    """The ego's sensor.

    Attributes:
        range_m: detection range from the mounting point [m].
        fov_deg: horizontal field of view, centred on the ego's heading [deg], (0, 360].
        mount_x_m: mounting point ahead of the ego's centre of gravity [m].
        mount_y_m: mounting point to the left of the ego's centre of gravity [m].
    """

    range_m: float = 200.0
    fov_deg: float = 360.0
    mount_x_m: float = 2.2
    mount_y_m: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, in_range, ("range_m",), lo=0.0, hi=MAX_SENSOR_RANGE_M, lo_open=True)
        check_fields(self, in_range, ("fov_deg",), lo=0.0, hi=360.0, lo_open=True)
        check_fields(
            self,
            in_range,
            ("mount_x_m", "mount_y_m"),
            lo=-MAX_MOUNT_OFFSET_M,
            hi=MAX_MOUNT_OFFSET_M,
        )


@dataclass(frozen=True)
class EventTrigger:
    """When an event fires: at a time, or when the vehicle is within a gap ahead of the ego.

    Attributes:
        at_s: simulation time [s].
        ahead_of_ego_below_m: fires once the vehicle's centre is less than this far ahead of the
            ego's centre along the road [m].
    """

    at_s: float | None = None
    ahead_of_ego_below_m: float | None = None

    def __post_init__(self) -> None:
        if (self.at_s is None) == (self.ahead_of_ego_below_m is None):
            raise ValueError("EventTrigger.at_s or ahead_of_ego_below_m: give exactly one")
        if self.at_s is not None:
            check_fields(self, nonnegative, ("at_s",))
        if self.ahead_of_ego_below_m is not None:
            check_fields(self, positive, ("ahead_of_ego_below_m",))


@dataclass(frozen=True)
class Event:
    """A scripted manoeuvre of a human-driven vehicle.

    Attributes:
        vehicle: SUMO vehicle id.
        action: "lane_change" (continuous, through SUMO's sublane model) or "set_speed".
        when: the trigger.
        to_lane: target lane index (lane_change).
        lateral_speed_mps: lateral speed of the lane change [m/s] (lane_change).
        lateral_offset_m: end offset from the target lane's centre, positive left [m].
        speed_mps: new desired speed (set_speed) [m/s].
    """

    vehicle: str
    action: Literal["lane_change", "set_speed"]
    when: EventTrigger
    to_lane: int | None = None
    lateral_speed_mps: float = 2.5
    lateral_offset_m: float = 0.0
    speed_mps: float | None = None

    def __post_init__(self) -> None:
        if self.action == "lane_change":
            if self.to_lane is None or self.to_lane < 0:
                raise ValueError(f"Event.to_lane must be a lane index >= 0, got {self.to_lane!r}")
            check_fields(self, in_range, ("lateral_speed_mps",), lo=0.1, hi=10.0)
            check_fields(
                self,
                in_range,
                ("lateral_offset_m",),
                lo=-MAX_LATERAL_OFFSET_M,
                hi=MAX_LATERAL_OFFSET_M,
            )
        if self.action == "set_speed":
            if self.speed_mps is None:
                raise ValueError("Event.speed_mps must be given for set_speed, got None")
            check_fields(self, in_range, ("speed_mps",), lo=0.0, hi=MAX_EVENT_SPEED_MPS)


@dataclass(frozen=True)
class EgoConfig:
    """The vehicle the planner drives.

    Attributes:
        id: SUMO vehicle id; control is taken when it departs.
        planner: a name in ``controllers/`` (pf-cs, pf-sp, pf-oapp), a path to such a YAML
            file, or ``module:Class`` for a user's planner.
        off_road_end_m: how far the ego's centre may go beyond the outer edge of the drivable
            lanes before the run ends with ``end_reason: left_road`` [m], [0, 1000]; None:
            leaving the road never ends the run (the ego is placed off the network).
    """

    id: str = "ego"
    planner: str = "pf-oapp"
    off_road_end_m: float | None = DEFAULT_OFF_ROAD_END_M

    def __post_init__(self) -> None:
        if self.off_road_end_m is not None:
            check_fields(self, in_range, ("off_road_end_m",), lo=0.0, hi=MAX_OFF_ROAD_END_M)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Paths are absolute once loaded.

    Attributes:
        name: scenario name in outputs and folder names (letters, digits, '.', '_', '-').
        network: SUMO ``.net.xml``.
        routes: SUMO route files.
        additional: SUMO additional files (vehicle types, ...).
        sumocfg: a ``.sumocfg`` instead of network/routes.
        step_length_s: SUMO step length [s].
        duration_s: simulated time [s].
        seed: random seed of SUMO and of our own randomness.
        ego: the controlled vehicle.
        sensor: the ego's sensor.
        events: scripted manoeuvres of human drivers.
        lateral_resolution_m: SUMO sublane resolution [m] (continuous lane changes); None
            passes none (SUMO's default lane-change model, or the sumocfg's own setting).
        sumo_options: extra SUMO command-line options, e.g. ["--threads", "1"].
    """

    name: str = "scenario"
    network: str | None = None
    routes: tuple[str, ...] = ()
    additional: tuple[str, ...] = ()
    sumocfg: str | None = None
    step_length_s: float = 0.05
    duration_s: float = 30.0
    seed: int = 42
    ego: EgoConfig = field(default_factory=EgoConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    events: tuple[Event, ...] = ()
    lateral_resolution_m: float | None = 0.25
    sumo_options: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_name("Scenario.name", self.name)
        check_step_length("Scenario.step_length_s", self.step_length_s)
        check_fields(self, positive, ("duration_s",))
        if self.lateral_resolution_m is not None:
            check_fields(self, positive, ("lateral_resolution_m",))
        check_seed("Scenario.seed", self.seed)
        for i, ev in enumerate(self.events):
            if ev.vehicle == self.ego.id:
                raise ValueError(
                    f"Scenario.events: events[{i}].vehicle {ev.vehicle!r} is the ego, which the "
                    "planner drives; events script the other vehicles"
                )
        check_sumo_options(self.sumo_options)
        if self.sumocfg is None and self.network is None:
            raise ValueError("Scenario.network: give a network (with routes) or a sumocfg")
        if self.sumocfg is not None and (self.network is not None or self.routes):
            raise ValueError("Scenario.sumocfg: give either a sumocfg or network/routes, not both")
        if self.sumocfg is not None and self.additional:
            raise ValueError(
                "Scenario.additional: not used with a sumocfg; list additional files in the "
                "sumocfg itself"
            )


#: SUMO options a scenario sets with its own keys (or the run sets): ``sumo_options`` may not
#: give them, since they would change the run behind the scenario's back -> the key to use
RESERVED_SUMO_OPTIONS = {
    "--end": "duration_s (or --end of oapp-sumo run)",
    "-e": "duration_s (or --end of oapp-sumo run)",
    "--begin": "duration_s",
    "-b": "duration_s",
    "--step-length": "step_length_s",
    "--seed": "seed (or --seed of oapp-sumo run)",
    "--random": "seed",
    "--lateral-resolution": "lateral_resolution_m",
    "-n": "network",
    "--net-file": "network",
    "-r": "routes",
    "--route-files": "routes",
    "-a": "additional",
    "--additional-files": "additional",
    "-c": "sumocfg",
    "--configuration-file": "sumocfg",
    "--fcd-output": "--fcd of oapp-sumo run",
}


def check_sumo_options(options: tuple[str, ...]) -> None:
    """Refuse ``sumo_options`` that a scenario key sets (:data:`RESERVED_SUMO_OPTIONS`)."""
    for opt in options:
        name = opt.split("=", 1)[0]
        if name in RESERVED_SUMO_OPTIONS:
            raise ValueError(
                f"Scenario.sumo_options: {name} is set by the scenario; use "
                f"{RESERVED_SUMO_OPTIONS[name]} instead, got {list(options)!r}"
            )


def shipped_scenarios() -> tuple[str, ...]:
    """Names of the scenarios that ship with the package (``oapp-sumo run NAME``)."""
    from oapp_sumo.config.resources import SCENARIOS_DIR

    return tuple(sorted(p.stem for p in SCENARIOS_DIR.glob("*.yaml") if not _is_study(p)))


def _is_study(path: Path) -> bool:
    """A study file (it has ``densities_veh_per_km_lane``), not a scenario."""
    return "densities_veh_per_km_lane:" in read_text(path)


def find_scenario(spec: Path) -> Path:
    """The file ``spec`` names: a path as given, else a shipped scenario of that name."""
    from oapp_sumo.config.resources import SCENARIOS_DIR

    spec = Path(spec)
    if spec.exists() or spec.suffix or len(spec.parts) > 1:
        return spec
    shipped = SCENARIOS_DIR / f"{spec.name}.yaml"
    if shipped.is_file() and spec.name in shipped_scenarios():
        return shipped
    raise UserError(
        f"{spec}: file not found; expected a scenario .yaml, a SUMO configuration or one of "
        f"the shipped scenarios: {', '.join(shipped_scenarios())}"
    )


#: root elements of a SUMO configuration file (``sumo -C`` writes ``configuration``)
SUMO_CONFIG_ROOTS = ("configuration", "sumoConfiguration")
ALLOWED_INPUTS = (
    "expected a scenario YAML (a mapping of scenario keys) or a SUMO configuration (XML with "
    "root element <configuration>, e.g. a .sumocfg or .cfg)"
)


def scenario_kind(path: Path) -> Literal["yaml", "sumocfg"]:
    """What ``path`` holds, judged by its content: a scenario YAML or a SUMO configuration.

    Anything else (another XML file, text that is not a YAML mapping, a binary file) is a
    :class:`UserError` naming the file and what is allowed.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: file not found")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (UnicodeDecodeError, OSError):
        if path.suffix in (".yaml", ".yml"):
            read_text(path, "scenario")  # says where the file is not UTF-8
        raise UserError(f"{path}: not a text file; {ALLOWED_INPUTS}") from None
    if "\x00" in text:
        raise UserError(f"{path}: not a text file; {ALLOWED_INPUTS}")
    if text.lstrip().startswith("<"):
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise UserError(f"{path}: not well-formed XML ({exc}); {ALLOWED_INPUTS}") from None
        tag = root.tag.rpartition("}")[2]
        if tag in SUMO_CONFIG_ROOTS:
            return "sumocfg"
        raise UserError(
            f"{path}: root element <{tag}> is not a SUMO configuration; {ALLOWED_INPUTS}"
        )
    if path.suffix in (".yaml", ".yml"):
        return "yaml"  # load_scenario explains what is wrong with it, if anything
    try:
        data = parse_yaml(text, str(path))
    except UserError:
        data = None
    if isinstance(data, dict):
        return "yaml"
    raise UserError(f"{path}: neither a scenario YAML nor a SUMO configuration; {ALLOWED_INPUTS}")


def load_scenario(path: Path) -> Scenario:
    """Load and validate a scenario YAML; relative paths are resolved against its folder.

    With a ``sumocfg``, the step length, lateral resolution and seed the YAML does not give
    are the configuration's own (SUMO's defaults where it has none).
    """
    path = Path(path)
    data = load_yaml(path)
    sc = build_dataclass(Scenario, data, str(path))
    base = path.parent
    src = str(path)
    sc = replace(
        sc,
        network=resolve_file(base, sc.network, "network", src) if sc.network else None,
        routes=tuple(resolve_file(base, r, f"routes[{i}]", src) for i, r in enumerate(sc.routes)),
        additional=tuple(
            resolve_file(base, r, f"additional[{i}]", src) for i, r in enumerate(sc.additional)
        ),
        sumocfg=resolve_file(base, sc.sumocfg, "sumocfg", src) if sc.sumocfg else None,
    )
    if sc.sumocfg is None:
        return sc
    own = _sumocfg_settings(Path(sc.sumocfg))
    try:
        return replace(sc, **{k: v for k, v in own.items() if k not in data})
    except ValueError as exc:  # the configuration's own step length or seed
        raise UserError(f"{sc.sumocfg}: {exc}") from None


#: SUMO's defaults of the settings a scenario also has (``sumo --help``)
SUMO_DEFAULT_STEP_LENGTH_S = 1.0
SUMO_DEFAULT_SEED = 23423


def sumo_config_options(path: Path) -> dict[str, str]:
    """The options a SUMO configuration file sets, ``{name: value}`` (e.g. ``step-length``).

    Every element below the root with a ``value`` attribute is an option, whatever section
    it is in (SUMO reads them so as well).
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UserError(f"{path}: not a readable SUMO configuration ({exc})") from None
    options: dict[str, str] = {}
    for elem in root.iter():
        if elem is not root and "value" in elem.attrib:
            options[elem.tag.rpartition("}")[2]] = elem.attrib["value"]
    return options


def _sumocfg_settings(path: Path) -> dict[str, float | int | None]:
    """The step length, lateral resolution and seed SUMO runs ``path`` with."""
    opts = sumo_config_options(path)

    def number(name: str, default: float | None, kind: type = float) -> float | int | None:
        text = opts.get(name)
        if text is None:
            return default
        try:
            return kind(text)
        except ValueError:
            raise UserError(
                f"{path}: option '{name}': value {text!r} is not allowed; expected a number"
            ) from None

    step = number("step-length", SUMO_DEFAULT_STEP_LENGTH_S)
    assert step is not None
    if not 0.0 < step <= 1.0:
        raise UserError(
            f"{path}: option 'step-length': value {step} is not allowed; the ego needs a step "
            "in (0, 1] s"
        )
    lateral = number("lateral-resolution", None)
    if lateral is not None and lateral <= 0:
        lateral = None  # SUMO: a resolution <= 0 switches the sublane model off
    return {
        "step_length_s": step,
        "lateral_resolution_m": lateral,
        "seed": number("seed", SUMO_DEFAULT_SEED, int),
    }


def scenario_from_sumocfg(path: Path, ego_id: str, planner: str) -> Scenario:
    """A scenario for a user's own SUMO configuration: take control of ``ego_id`` when it
    departs, and keep the configuration's step length, lateral resolution and seed."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: file not found")
    try:
        return Scenario(
            name=safe_name(path.stem),
            sumocfg=str(path.resolve()),
            ego=EgoConfig(id=ego_id, planner=planner),
            duration_s=3600.0,
            **_sumocfg_settings(path),  # type: ignore[arg-type]
        )
    except ValueError as exc:  # the configuration's own step length or seed
        raise UserError(f"{path}: {exc}") from None
