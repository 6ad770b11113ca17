"""The legend of an exported view: an HTML element laid over the page's corner, not geometry in
the scene, so it never hides the object and the camera never loses it.

The live Meshcat page takes no page elements from Drake, so there the scene tree's folder names
state the same scales (`Scale.label`).
"""

import html
from dataclasses import dataclass

import numpy as np

from .draw import colormap

ELEMENT_ID = "eqv-legend"
GRADIENT_STOPS = 11
_STYLE = ("position:fixed;left:12px;bottom:12px;z-index:10;pointer-events:none;"
          "font:13px/1.35 sans-serif;color:#111;background:rgba(255,255,255,0.9);"
          "padding:8px 10px;border-radius:4px;box-shadow:0 1px 4px rgba(0,0,0,0.3)")


@dataclass(frozen=True)
class Scale:
    """A colour scale: what it measures, its matplotlib colour map and its ends' colours in words."""

    quantity: str
    cmap: str
    low: str  # the colour of vmin, in words
    high: str  # the colour of vmax
    vmin: float = 0.0
    vmax: float = 1.0

    @property
    def label(self) -> str:
        return f"{self.quantity} {self.vmin:g} {self.low} to {self.vmax:g} {self.high}"


AFFORDANCE = Scale(quantity="affordance", cmap="viridis", low="purple", high="yellow")
SCORE = Scale(quantity="critic score", cmap="RdYlGn", low="red", high="green")


@dataclass(frozen=True)
class Swatch:
    """One colour of a categorical legend (e.g. success green)."""

    label: str
    rgb: tuple


def _css(rgb) -> str:
    r, g, b = (round(float(c) * 255) for c in rgb[:3])
    return f"rgb({r},{g},{b})"


def _scale_row(scale: Scale) -> str:
    values = np.linspace(scale.vmin, scale.vmax, GRADIENT_STOPS)
    stops = ",".join(_css(c) for c in colormap(values, name=scale.cmap, vmin=scale.vmin, vmax=scale.vmax))
    bar = f'<span style="display:inline-block;width:150px;height:12px;background:linear-gradient(to right,{stops})">'
    return (f'<div>{html.escape(scale.quantity)} ({html.escape(scale.cmap)})</div>'
            f'<div style="white-space:nowrap">{scale.vmin:g} {bar}</span> {scale.vmax:g}</div>')


def _swatch_row(swatches: tuple[Swatch, ...]) -> str:
    items = "".join(f'<span style="white-space:nowrap;margin-right:10px"><span style="display:inline-block;'
                    f'width:11px;height:11px;background:{_css(s.rgb)}"></span> {html.escape(s.label)}</span>'
                    for s in swatches)
    return f"<div>{items}</div>"


def overlay_html(*, scales: tuple[Scale, ...] = (), swatches: tuple[Swatch, ...] = ()) -> str:
    """A fixed element in the page's bottom-left corner: a gradient bar per scale, then one row of
    swatches. Empty when there is nothing to explain."""
    rows = [_scale_row(s) for s in scales] + ([_swatch_row(tuple(swatches))] if swatches else [])
    if not rows:
        return ""
    return f'<div id="{ELEMENT_ID}" style="{_STYLE}">{"".join(rows)}</div>'
