"""The exported views' legend: a page element whose words match its colours."""

import re

import matplotlib.colors
import numpy as np
import pytest

from eqv_planner.viz.draw import colormap
from eqv_planner.viz.legend import AFFORDANCE, ELEMENT_ID, GRADIENT_STOPS, SCORE, Swatch, overlay_html

WORDS = ("red", "orange", "yellow", "green", "blue", "purple")  # the basic hue names


def _nearest_word(rgb) -> str:
    """The colour word whose hue is nearest (the maps' ends are saturated, so hue names them)."""
    hue = matplotlib.colors.rgb_to_hsv(rgb)[0]

    def distance(word):
        d = abs(matplotlib.colors.rgb_to_hsv(matplotlib.colors.to_rgb(word))[0] - hue)
        return min(d, 1 - d)
    return min(WORDS, key=distance)


@pytest.mark.parametrize("scale", [AFFORDANCE, SCORE])
def test_scale_words_name_its_end_colours(scale):
    low, high = colormap([scale.vmin, scale.vmax], name=scale.cmap, vmin=scale.vmin, vmax=scale.vmax)
    assert (_nearest_word(low), _nearest_word(high)) == (scale.low, scale.high)
    assert scale.label == f"{scale.quantity} 0 {scale.low} to 1 {scale.high}"


def test_overlay_is_one_fixed_element_with_each_scales_gradient():
    html = overlay_html(scales=(AFFORDANCE, SCORE), swatches=(Swatch(label="success <ok>", rgb=(0.1, 0.8, 0.2)),))
    assert "\n" not in html and html.startswith(f'<div id="{ELEMENT_ID}" style="position:fixed;')
    assert "pointer-events:none" in html  # the camera still orbits under it
    for scale in (AFFORDANCE, SCORE):
        assert f"{scale.quantity} ({scale.cmap})" in html
        expected = [tuple(round(c * 255) for c in rgb) for rgb in colormap(np.linspace(0, 1, GRADIENT_STOPS),
                                                                                 name=scale.cmap)]
        gradients = re.findall(r"linear-gradient\(to right,([^)]*\)(?:,rgb\([^)]*\))*)\)", html)
        stops = [[tuple(map(int, m)) for m in re.findall(r"rgb\((\d+),(\d+),(\d+)\)", g)] for g in gradients]
        assert expected in stops, scale
    assert "success &lt;ok&gt;" in html and "rgb(26,204,51)" in html  # escaped label, its colour


def test_nothing_to_explain_gives_no_element():
    assert overlay_html() == ""
