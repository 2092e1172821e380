"""Planner and controller parameter sets (``controllers/*.yaml``) and ``--planner`` resolution.

A parameter set is a YAML file with the sections ``planner``, ``field``, ``rss``, ``speed``,
``perception``, ``controller`` and ``vehicle``; each maps onto a frozen dataclass and is
validated strictly. ``extends: other.yaml`` (relative to the file) takes another set as the
base and overrides it key by key: ``pf-cs.yaml`` and ``pf-sp.yaml`` extend ``pf-oapp.yaml``
and change only the two switches, so the three planners share every other parameter.

``--planner`` accepts a name in ``controllers/`` (``pf-cs``, ``pf-sp``, ``pf-oapp``), a path
to such a file, or ``module:Class`` for a user's :class:`~oapp_sumo.planning.planner.Planner`
subclass (constructed without arguments; perception, controller and vehicle then come from
``pf-oapp.yaml``).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from oapp_sumo.config.loader import UserError, build_dataclass, load_yaml, merge_mappings, to_plain
from oapp_sumo.config.resources import CONTROLLERS_DIR
from oapp_sumo.core.control import ControllerParams
from oapp_sumo.core.dynamics import BicycleParams
from oapp_sumo.core.oapp import SpeedRefParams
from oapp_sumo.core.perception import PerceptionParams
from oapp_sumo.core.phantom import PhantomParams
from oapp_sumo.core.potential import FieldParams
from oapp_sumo.core.rss import RSSParams
from oapp_sumo.planning.anticipate import AnticipatingPlanner
from oapp_sumo.planning.planner import PFPlanner, PFPlannerConfig, Planner

BUILTIN = (
    "pf-cs",
    "pf-sp",
    "pf-oapp",
    "pf-oapp-anticipate",
    "paper-pf-cs",
    "paper-pf-sp",
    "paper-pf-oapp",
)
"""Built-in ``--planner`` names: the drivable defaults (``controllers/pf-*.yaml``, with our
extension ``pf-oapp-anticipate``) and the paper's exact sets (``controllers/paper/pf-*.yaml``)."""
SECTIONS = (
    "planner",
    "field",
    "rss",
    "speed",
    "perception",
    "controller",
    "vehicle",
    "phantoms",
)
"""``phantoms`` (optional): a set with it builds :class:`AnticipatingPlanner` (phantom
vehicles in the blind area bound the speed; :mod:`oapp_sumo.core.phantom`)."""


@dataclass(frozen=True)
class PlannerSection:
    """The ``planner`` section: the switches and path settings of :class:`PFPlannerConfig`.

    Its fields are PFPlannerConfig's scalar fields with the same defaults (a test checks it);
    ``speed_mode`` is a plain string here so that PFPlannerConfig's own check reports it.
    """

    name: str = "pf-oapp"
    speed_mode: str = "field"
    occlusion_aware: bool = True
    cruise_speed_mps: float | None = None
    horizon_s: float = 2.0
    path_dt_s: float = 0.1
    alpha2_rate_per_s: float = 2.0
    max_lateral_accel_mps2: float | None = None
    rss_proper_response: bool = False
    desired_speed_gain_per_s: float | None = None
    rss_floor: bool = False
    rss_lateral_response: bool = False


@dataclass(frozen=True)
class PlannerSet:
    """A resolved ``--planner``: how to build the planner, and the layers around it."""

    name: str
    source: str
    make_planner: Callable[[], Planner]
    planner_config: PFPlannerConfig | None
    perception: PerceptionParams
    controller: ControllerParams
    vehicle: BicycleParams
    #: the set's ``rss`` section: the run's ground-truth RSS check (for every planner,
    #: a user's class included, which takes the base set's)
    rss: RSSParams
    #: the set's ``phantoms`` section (None: no phantoms, a plain PFPlanner)
    phantoms: PhantomParams | None = None

    def resolved(self) -> dict[str, Any]:
        """Plain data of every parameter, for ``config.yaml`` next to the outputs."""
        return {
            "name": self.name,
            "source": self.source,
            "planner": to_plain(self.planner_config) if self.planner_config else self.source,
            "perception": to_plain(self.perception),
            "controller": to_plain(self.controller),
            "vehicle": to_plain(self.vehicle),
            **({"phantoms": to_plain(self.phantoms)} if self.phantoms else {}),
        }


def _read_chain(path: Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    path = path.resolve()
    if path in seen:
        raise UserError(f"{path}: key 'extends': circular reference")
    data = load_yaml(path)
    parent = data.pop("extends", None)
    for key in data:
        if key not in SECTIONS:
            raise UserError(
                f"{path}: unknown key '{key}'; allowed keys: extends, {', '.join(SECTIONS)}"
            )
        if not isinstance(data[key], Mapping):
            raise UserError(f"{path}: key '{key}': expected a mapping")
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise UserError(f"{path}: key 'extends': value {parent!r} is not a file name")
    return merge_mappings(_read_chain(path.parent / parent, (*seen, path)), data)


def load_parameter_set(path: Path) -> PlannerSet:
    """Load and validate a ``controllers/*.yaml`` parameter set."""
    path = Path(path)
    data = _read_chain(path)
    src = str(path)
    section = build_dataclass(PlannerSection, data.get("planner", {}), src, "planner.")
    field = build_dataclass(FieldParams, data.get("field", {}), src, "field.")
    speed_data = dict(data.get("speed", {}))
    speed_data.setdefault("criterion_force", field.attractive_force)
    speed_data.setdefault("virtual_mass", 0.25)
    speed = build_dataclass(SpeedRefParams, speed_data, src, "speed.")
    rss = build_dataclass(RSSParams, data.get("rss", {}), src, "rss.")
    try:
        cfg = PFPlannerConfig(**asdict(section), field=field, rss=rss, speed=speed)
    except ValueError as exc:
        raise UserError(f"{src}: key 'planner': {exc}") from None
    phantoms = (
        build_dataclass(PhantomParams, data["phantoms"], src, "phantoms.")
        if "phantoms" in data
        else None
    )

    def make_planner() -> Planner:
        return PFPlanner(cfg) if phantoms is None else AnticipatingPlanner(cfg, phantoms)

    return PlannerSet(
        name=cfg.name,
        source=src,
        make_planner=make_planner,
        planner_config=cfg,
        perception=build_dataclass(
            PerceptionParams, data.get("perception", {}), src, "perception."
        ),
        controller=build_dataclass(
            ControllerParams, data.get("controller", {}), src, "controller."
        ),
        vehicle=build_dataclass(BicycleParams, data.get("vehicle", {}), src, "vehicle."),
        rss=rss,
        phantoms=phantoms,
    )


def _user_class(spec: str) -> PlannerSet:
    """``module:Class``: import the module, check the class and build it once (so that a
    class that cannot be built fails now, in one line, not in the middle of a run)."""
    module_name, _, class_name = spec.partition(":")
    if not module_name or not class_name.isidentifier():
        raise UserError(
            f"--planner: value {spec!r} is not allowed; expected module:Class, e.g. "
            "my_planners:Cautious (the module importable from the current folder)"
        )
    try:
        module = importlib.import_module(module_name)
    except SyntaxError as exc:
        raise UserError(
            f"--planner: cannot import module {module_name!r}: SyntaxError: {exc.msg} "
            f"({exc.filename}, line {exc.lineno})"
        ) from None
    except ImportError as exc:
        raise UserError(f"--planner: cannot import module {module_name!r}: {exc}") from None
    except Exception as exc:  # the module itself fails when imported
        raise UserError(
            f"--planner: cannot import module {module_name!r}: {type(exc).__name__}: {exc}"
        ) from None
    if not hasattr(module, class_name):
        raise UserError(
            f"--planner: module {module_name!r} ({getattr(module, '__file__', '?')}) has no "
            f"class {class_name!r}"
        )
    cls = getattr(module, class_name)
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise UserError(
            f"--planner: {spec!r} is not a subclass of oapp_sumo.planning.planner.Planner "
            f"(it is {type(cls).__name__} {cls!r:.60})"
        )
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ())))
        raise UserError(f"--planner: {spec!r} is abstract: it does not implement {missing}")
    try:
        cls()
    except TypeError as exc:
        raise UserError(
            f"--planner: {spec!r} cannot be built without arguments ({exc}); a planner "
            "class is constructed as Class()"
        ) from None
    except Exception as exc:
        raise UserError(
            f"--planner: {spec!r} raised {type(exc).__name__} when built: {exc}"
        ) from None
    base = load_parameter_set(CONTROLLERS_DIR / "pf-oapp.yaml")
    name = getattr(cls, "name", class_name) or class_name
    return replace(base, name=str(name), source=spec, make_planner=cls, planner_config=None)


def planner_files(spec: str, base_dir: Path | None = None) -> list[Path]:
    """The files a ``--planner`` spec reads: a parameter set and every file it ``extends``,
    or the source file of a ``module:Class``'s module (for fingerprints: a file edited at the
    same path changes the planner)."""
    if spec in BUILTIN:
        sub = "paper/" if spec.startswith("paper-") else ""
        path = CONTROLLERS_DIR / f"{sub}{spec.removeprefix('paper-')}.yaml"
    elif spec.endswith((".yaml", ".yml")):
        path = Path(spec)
        if not path.is_absolute() and base_dir is not None and not path.exists():
            path = base_dir / path
    else:
        module = importlib.import_module(spec.partition(":")[0])
        source = getattr(module, "__file__", None)
        return [Path(source).resolve()] if source else []
    files: list[Path] = []
    while path.resolve() not in files:
        files.append(path.resolve())
        parent = load_yaml(path).get("extends")
        if not isinstance(parent, str):
            break
        path = path.resolve().parent / parent
    return files


def resolve_planner(spec: str, base_dir: Path | None = None) -> PlannerSet:
    """Resolve ``--planner`` (a built-in name, a YAML path, or ``module:Class``)."""
    if spec in BUILTIN:
        sub = "paper/" if spec.startswith("paper-") else ""
        return load_parameter_set(CONTROLLERS_DIR / f"{sub}{spec.removeprefix('paper-')}.yaml")
    if spec.endswith((".yaml", ".yml")):
        p = Path(spec)
        if not p.is_absolute() and base_dir is not None and not p.exists():
            p = base_dir / p
        return load_parameter_set(p)
    if ":" in spec:
        return _user_class(spec)
    raise UserError(
        f"--planner: value {spec!r} is not allowed; expected one of {', '.join(BUILTIN)}, "
        "a path to a .yaml parameter set, or module:Class"
    )
