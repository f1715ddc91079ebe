"""The numpy-only learning example learns: the cross-entropy method lifts the return of a
hover-from-offset task well above the zero policy's (hover thrust, no rate command)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))  # noqa: E402

import cem_hover  # noqa: E402


def test_cem_improves_the_hover_return_by_a_stated_margin():
    history = cem_hover.train(log=lambda s: None)  # the example's defaults
    zero, trained = history[0], history[-1]
    steps = 3.0 * 400  # the return's ceiling: 1 per control step of a 3 s episode
    # The zero policy drifts out of the 2 m box on its initial tilt (about 55 % of the ceiling);
    # the trained linear policy must gain at least an eighth of the ceiling over it, measured on
    # start states it was not trained on (seen: 658 -> 956 of 1200).
    assert trained > zero + steps / 8, history
