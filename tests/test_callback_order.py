"""The order of a model's callbacks is written once (layout.CALLBACK_ORDER);
the slots the engine reads, the signatures and the generated address list
follow it."""
from __future__ import annotations

from locomotor.engine import callbacks, codegen, layout
from locomotor.models import get_model


def test_every_slot_is_its_callbacks_place_in_the_order():
    slots = {name: value for name, value in vars(layout).items() if name.startswith("CB_")}
    assert slots == {f"CB_{name.upper()}": i for i, name in enumerate(layout.CALLBACK_ORDER)}
    assert layout.N_CALLBACKS == len(layout.CALLBACK_ORDER) == len(set(layout.CALLBACK_ORDER))


def test_signatures_follow_the_order():
    assert tuple(callbacks.CALLBACK_SIGNATURES) == layout.CALLBACK_ORDER


def test_a_generated_module_lists_its_callbacks_in_that_order():
    module = codegen.compiled_module(get_model("rimless-wheel"), specialise=True, debug=False)
    expected = [getattr(module, f"model_{name}").address for name in layout.CALLBACK_ORDER]
    assert module.CALLBACKS.tolist() == expected
    assert module.TABLES.callbacks is module.CALLBACKS
