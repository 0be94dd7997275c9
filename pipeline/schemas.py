"""Structured-config schemas shared by more than one stage, and the one generator that derives schemas.

A schema is a plain (mutable) dataclass with the fields and defaults of a library dataclass (or the keyword
arguments of a library constructor), so defaults live in the library only and a typo in an override fails.
OmegaConf would make a frozen dataclass read-only, which would refuse command-line overrides; the stages
turn composed nodes back into the frozen library dataclasses (``dataclass_with_tuples``, the ``*_config``
functions below).
"""
# No ``from __future__ import annotations``: Hydra reads the schema annotations at runtime, also in joblib
# workers, where string annotations could not be resolved.
import dataclasses
import inspect
import typing
from typing import Any, Optional

from omegaconf import MISSING, OmegaConf

from perception.assets.layout import GeneratorConfig
from perception.assets.real_size import RealSizeConfig
from perception.belief.config import BeliefConfig
from perception.belief.detector_source import DetectorBeliefConfig
from perception.dataset.render_job import RenderJob
from perception.detector.config import DetectorConfig, NoiseConfig
from perception.detector.refine import RefineConfig
from perception.world.camera import CameraConfig
from perception.world.scene import SceneConfig


def _omegaconf_type(annotation: Any, default: Any) -> Any:
    """``annotation`` where OmegaConf can type-check it, else ``Any`` (e.g. callables, custom classes)."""
    try:
        probe = dataclasses.make_dataclass("_Probe", [("value", annotation, dataclasses.field(
            default_factory=lambda: default))])
        OmegaConf.structured(probe)
    except Exception:  # OmegaConf raises several types for unsupported annotations
        return Any
    return annotation


def _library_fields(cls: type) -> list[tuple[str, Any, Any]]:
    """(name, annotation, default) of dataclass ``cls``'s fields, or of ``cls.__init__``'s keyword arguments;
    the default is ``dataclasses.MISSING`` where there is none."""
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        out = []
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else (
                f.default_factory() if f.default_factory is not dataclasses.MISSING else dataclasses.MISSING)
            out.append((f.name, hints.get(f.name, Any), default))
        return out
    hints = typing.get_type_hints(cls.__init__)
    return [(p.name, hints.get(p.name, Any), dataclasses.MISSING if p.default is p.empty else p.default)
            for p in inspect.signature(cls.__init__).parameters.values()
            if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def schema_of(cls: type, name: str, module: Optional[str] = None, extra: tuple = (), doc: Optional[str] = None) -> type:
    """A mutable Hydra schema named ``name``: the ``extra`` (name, type, field) specs, then the fields and
    defaults of library dataclass ``cls`` (or its constructor's keyword arguments).

    ``module``: the module that keeps the schema as an attribute of that name, so pickling (joblib workers)
    finds it by reference. Real type hints are used (string annotations break in those workers); where
    OmegaConf cannot check one the field is ``Any``. Every default is a ``default_factory`` (OmegaConf turns
    tuples into lists); a field without a default is required (``MISSING``).
    """
    fields = list(extra)
    taken = {spec[0] for spec in extra}
    for field_name, annotation, default in _library_fields(cls):
        if field_name in taken:
            raise ValueError(f"{cls.__name__} may not have a field called {field_name!r} (the stage uses it)")
        annotation = _omegaconf_type(annotation, default)
        spec = (dataclasses.field(default=MISSING) if default is dataclasses.MISSING
                else dataclasses.field(default_factory=lambda d=default: list(d) if isinstance(d, tuple) else d))
        fields.append((field_name, annotation, spec))
    schema = dataclasses.make_dataclass(name, fields)
    if module is not None:
        schema.__module__ = module
    if doc is not None:
        schema.__doc__ = doc
    return schema


def dataclass_with_tuples(cls: type, values: dict) -> Any:
    """``cls(**values)`` with lists turned back into the tuples OmegaConf turned them into lists from."""
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def _plain(node) -> dict:
    """A composed node (DictConfig or dict; None: empty) as a plain dict."""
    if node is None:
        return {}
    return dict(node) if isinstance(node, dict) else OmegaConf.to_container(node, resolve=True)


GeneratorSchema = schema_of(GeneratorConfig, "GeneratorSchema", __name__)
CameraSchema = schema_of(CameraConfig, "CameraSchema", __name__)
SceneSchema = schema_of(SceneConfig, "SceneSchema", __name__)
NoiseSchema = schema_of(NoiseConfig, "NoiseSchema", __name__)
RefineSchema = schema_of(RefineConfig, "RefineSchema", __name__)
BeliefSchema = schema_of(BeliefConfig, "BeliefSchema", __name__)
ModelSchema = schema_of(DetectorConfig, "ModelSchema", __name__, (("name", str, dataclasses.field(default=MISSING)),))


@dataclasses.dataclass
class ObjectSchema:
    """The ``object`` group (``conf/object/``): generated objects of a family, or real PartNet-Mobility
    folders (one ``path``, or every folder under ``root`` holding a mobility.urdf, optionally only ``ids``),
    used at real-world size (``perception.assets.real_size``: ``height``/``scale``, ``mass``, ``on_floor``)."""

    name: str = MISSING
    source: str = "generated"  # generated | partnet_mobility
    seed: int = RenderJob().object_seed
    path: Optional[str] = None
    root: Optional[str] = None
    ids: Optional[list] = None
    height: Optional[float] = None  # m; None: the category's typical height (real_size.CATEGORY_HEIGHTS)
    scale: Optional[float] = None  # m per PartNet-Mobility unit, over height
    mass: float = RealSizeConfig.mass  # kg, the whole real object (the generated cabinets' median)
    on_floor: bool = RealSizeConfig.on_floor
    density: float = SceneConfig.density
    generator: GeneratorSchema = dataclasses.field(default_factory=GeneratorSchema)


@dataclasses.dataclass
class DetectorBeliefSchema:
    """``detector.*`` of the belief and plan stages: the detector belief (``DetectorBeliefConfig``) and its
    checkpoint, a detector ``step_XXXXXXX.pt`` or a training run dir (its latest checkpoint)."""

    checkpoint: Optional[str] = None
    views: int = DetectorBeliefConfig.views
    belief: BeliefSchema = dataclasses.field(default_factory=BeliefSchema)
    noise: NoiseSchema = dataclasses.field(default_factory=NoiseSchema)
    refine: RefineSchema = dataclasses.field(default_factory=RefineSchema)


def refine_config(node) -> RefineConfig:
    """The library ``RefineConfig`` of a composed ``refine`` node (a dict or DictConfig; None: defaults)."""
    return dataclass_with_tuples(RefineConfig, dataclasses.asdict(RefineConfig()) | _plain(node))


def model_config(node) -> DetectorConfig:
    """The library ``DetectorConfig`` of a composed ``model`` group (its ``name`` is only a label)."""
    values = _plain(node)
    values.pop("name", None)
    return DetectorConfig(**values)


def detector_belief_config(node, num_particles: Optional[int] = None) -> DetectorBeliefConfig:
    """The library ``DetectorBeliefConfig`` of a composed ``detector`` node (its ``checkpoint`` is resolved
    apart); ``num_particles`` overrides ``detector.belief.num_particles`` where given."""
    values = _plain(node)
    belief = dataclasses.asdict(BeliefConfig()) | values.get("belief", {})
    if num_particles is not None:
        belief["num_particles"] = int(num_particles)
    return DetectorBeliefConfig(
        views=int(values.get("views", DetectorBeliefConfig.views)),
        belief=dataclass_with_tuples(BeliefConfig, belief),
        noise=NoiseConfig(**(dataclasses.asdict(NoiseConfig()) | values.get("noise", {}))),
        refine=refine_config(values.get("refine")))


@dataclasses.dataclass
class BeliefStageSchema:
    """The belief stage (``conf/belief.yaml``), which the coverage study extends: the detector beliefs of
    ``num_objects`` objects observed closed."""

    paths: Any = MISSING
    object: ObjectSchema = MISSING
    camera: CameraSchema = MISSING
    scene: SceneSchema = dataclasses.field(default_factory=SceneSchema)
    detector: DetectorBeliefSchema = dataclasses.field(default_factory=DetectorBeliefSchema)
    num_objects: int = 1  # generated objects object.seed, object.seed + 1, ... (a real set: its objects)
    seed: int = 0
    objects_dir: str = MISSING  # where generated objects are written (resumable)
    out_dir: str = MISSING
    device: str = "cpu"
    num_threads: int = 1  # torch CPU threads (see conf/train_detector.yaml)
    draw: bool = True
