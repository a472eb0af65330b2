"""The model registry: name -> factory, imported lazily so that
``locomotor models`` does not import every model module."""
from __future__ import annotations

import importlib

from ..model import Model, ModelError
from ..suggest import did_you_mean

# name: (module, factory[, options]). A factory takes keyword options (e.g. a
# leg-placement policy) and returns a Model; a name may fix some options.
REGISTRY: dict[str, tuple] = {
    "simplest-walker": ("locomotor.models.simplest_walker", "simplest_walker"),
    "rimless-wheel": ("locomotor.models.rimless_wheel", "rimless_wheel"),
    "slip": ("locomotor.models.slip", "slip"),
    "slip-retraction": ("locomotor.models.slip", "slip", {"policy": "retraction"}),
    "slip-recirculation": ("locomotor.models.slip", "slip", {"policy": "recirculation"}),
    # AKH-factored, AKH-clock
    "slip-akh": ("locomotor.models.slip_akh", "slip_akh"),
    "slip-pitch": ("locomotor.models.slip_pitch", "slip_pitch"),
    "rhex-slip": ("locomotor.models.rhex_slip", "rhex_slip"),
    "lls": ("locomotor.models.lls", "lls"),
    # Dilmac-thesis
    "compass-gait": ("locomotor.models.compass_gait", "compass_gait"),
    "slip-motor": ("locomotor.models.slip_motor", "slip_motor"),
    "bslip": ("locomotor.models.bslip", "bslip"),
    "bar-robot": ("locomotor.models.bar_robot", "bar_robot"),
    "steinkamp-hopper": ("locomotor.models.steinkamp_hopper", "steinkamp_hopper"),
    "steinkamp-hopper-slot-leg": ("locomotor.models.steinkamp_hopper", "steinkamp_hopper", {"slot": "leg"}),
    "steinkamp-hopper-held": ("locomotor.models.steinkamp_hopper", "steinkamp_hopper", {"held": True}),
    "rhex": ("locomotor.models.rhex", "rhex"),
}


def model_names() -> list[str]:
    """The names of the registered models, sorted (``locomotor models``).

    Returns
    -------
    list of str

    Examples
    --------
    >>> import locomotor as lm
    >>> "slip" in lm.model_names() and "rhex" in lm.model_names()
    True
    """
    return sorted(REGISTRY)


# (name, options) -> the registered model built with them: a model is
# immutable declaration, so each is built (and validated) once per process
_built: dict[tuple, Model] = {}


def get_model(name: str | Model, **options) -> Model:
    """The registered model called ``name``, built once per process.

    Parameters
    ----------
    name : str or Model
        A name of :func:`model_names`; a :class:`Model` is returned as is.
    **options
        The model's own options (``slip``'s ``policy``...).

    Returns
    -------
    Model

    Raises
    ------
    ModelError
        An unknown name (the message lists the known ones), or options the
        model does not take.

    Examples
    --------
    >>> import locomotor as lm
    >>> model = lm.get_model("slip")
    >>> [mode.name for mode in model.modes], {p.name: p.default for p in model.params}["k"]
    (['flight', 'stance'], 20000.0)
    """
    if isinstance(name, Model):
        return name
    if not options:
        built = _built.get((name, ()))
        if built is not None:
            return built
    if name not in REGISTRY:
        raise ModelError(f"unknown model {name!r}; available: {', '.join(model_names())}"
                         + did_you_mean(name, model_names()))
    try:
        key = (name, tuple(sorted(options.items())))
        hash(key)
    except TypeError:
        key = None
    if key is not None and key in _built:
        return _built[key]
    module, factory, *fixed = REGISTRY[name]
    model = getattr(importlib.import_module(module), factory)(**{**(fixed[0] if fixed else {}), **options})
    if key is not None:
        _built[key] = model
    return model
