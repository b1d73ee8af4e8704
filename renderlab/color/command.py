"""``renderlab color``: one colour converted between RGB, CMY and CMYK, for the exercises.

Values are sRGB-encoded (display) values, what a printer receives. Each model's values are
all on one scale: 0-1, or 0-255 (the course's RGB; a bare value > 1 selects it, and then
every value must be a whole number); a value ending in ``%`` is a percentage on its own.
RGB may also be one hex colour, ``#ff8000``, ``ff8000`` or ``#f80``.
"""

from __future__ import annotations

import re

import numpy as np

from renderlab.color.cmyk import cmy_to_cmyk, cmy_to_rgb, cmyk_to_cmy, rgb_to_cmy
from renderlab.errors import RenderlabError

__all__ = ["MODELS", "parse_color", "convert", "color_lines", "color_command"]

#: Model name -> its channel letters.
MODELS = {"rgb": "RGB", "cmy": "CMY", "cmyk": "CMYK"}

_HEX = re.compile(r"#?([0-9a-fA-F]{6}|[0-9a-fA-F]{3})")
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")


def _hex(text: str) -> np.ndarray:
    digits = _HEX.fullmatch(text).group(1)
    if len(digits) == 3:
        digits = "".join(d * 2 for d in digits)
    return np.array([int(digits[i:i + 2], 16) for i in (0, 2, 4)], np.float64) / 255.0


def parse_color(model: str, values) -> tuple[np.ndarray, str]:
    """The values of ``model`` as floats in [0, 1], and the scale they were read on.

    Raises
    ------
    RenderlabError
        One line: wrong count, not a number, mixed scales, out of range.
    """
    names = MODELS[model]
    values = list(values)
    if model == "rgb" and len(values) == 1 and _HEX.fullmatch(values[0]):
        return _hex(values[0]), "hex"
    if len(values) != len(names):
        hint = (" or one hex colour such as '#ff8000' (quote it: an unquoted # starts a "
                "shell comment)") if model == "rgb" else ""
        raise RenderlabError(f"{model} needs {len(names)} values ({', '.join(names)}), "
                             f"0-1 or 0-255{hint}; got " + (f"{len(values)}: {' '.join(values)}"
                                                               if values else "none"))
    out, bare = np.empty(len(names)), []
    for k, (name, text) in enumerate(zip(names, values)):
        number = text[:-1] if text.endswith("%") else text
        if not _NUMBER.fullmatch(number):
            raise RenderlabError(f"{model} {name}: expected a number (0-1, 0-255 or a "
                                 f"percentage such as 20%), got {text!r}")
        v = float(number)
        if text.endswith("%"):
            if not 0 <= v <= 100:
                raise RenderlabError(f"{model} {name}: {text} is outside 0%-100%")
            out[k] = v / 100.0
        else:
            bare.append((k, name, text, v))
    for k, name, text, v in bare:
        if v < 0:
            raise RenderlabError(f"{model} {name}: {text} is negative; values are 0-1 or 0-255")
    wide = [b for b in bare if b[3] > 1]
    scale = "0-255" if wide else "0-1"
    if wide:
        big = wide[0]
        for k, name, text, v in bare:
            if v > 255:
                raise RenderlabError(f"{model} {name}: {text} is above 255; values are 0-1 "
                                     f"or 0-255")
            if v != int(v):
                raise RenderlabError(
                    f"{model}: mixed scales: {big[1]} = {big[2]} is on the 0-255 scale but "
                    f"{name} = {text} is not a whole number; give every value in 0-255 or "
                    f"every value in 0-1")
    for k, name, text, v in bare:
        out[k] = v / 255.0 if wide else v
    if any(t.endswith("%") for t in values):
        scale = "percent" if not bare else f"{scale} and percent"
    return out, scale


def convert(model: str, values: np.ndarray) -> dict:
    """{model: values in [0, 1]} for rgb, cmy and cmyk, from one colour of ``model``."""
    values = np.asarray(values, np.float64)
    if model == "rgb":
        cmy = rgb_to_cmy(values)
    elif model == "cmy":
        cmy = values
    else:
        cmy = cmyk_to_cmy(values)
    return {"rgb": cmy_to_rgb(cmy), "cmy": cmy, "cmyk": cmy_to_cmyk(cmy)}


def _num(v: float, places: int) -> str:
    text = f"{v:.{places}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _percent(model: str, values) -> str:
    return "  ".join(f"{n} {_num(v * 100, 2)} %" for n, v in zip(MODELS[model], values))


def color_lines(model: str, values: np.ndarray, to: str | None = None) -> list[str]:
    """The lines ``renderlab color`` prints: each model (or only ``to``) of one colour."""
    conv = convert(model, values)
    lines = []
    if to in (None, "rgb"):
        rgb = np.clip(conv["rgb"], 0.0, 1.0)
        hexa = "#" + "".join(f"{int(round(v * 255)):02x}" for v in rgb)
        lines.append(f"rgb    0-255: {' '.join(_num(v * 255, 2) for v in rgb)}   "
                     f"0-1: {' '.join(_num(v, 4) for v in rgb)}   hex: {hexa}")
    for name in ("cmy", "cmyk"):
        if to in (None, name):
            lines.append(f"{name:<6} {_percent(name, conv[name])}   "
                         f"0-1: {' '.join(_num(v, 4) for v in conv[name])}")
    return lines


def color_command(model: str, values, to: str | None = None) -> int:
    """Print the conversions of one colour; bad values raise a one-line RenderlabError."""
    parsed, scale = parse_color(model, values)
    if to is None:
        print(f"{model} {' '.join(values)} (read as {scale}; sRGB-encoded display values)")
    for line in color_lines(model, parsed, to):
        print(line)
    return 0
