"""The barcode palette: colours (RGB to paint, HSV box to detect), the 3-band code of each
object kind, and the pole geometry — one YAML file read by renderer and detector."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ..core.percept import KIND_NAMES
from ..files import read_yaml

DEFAULT_PALETTE = Path(__file__).resolve().parent.parent / "config" / "palette.yaml"


class PaletteError(ValueError):
    """A palette file is malformed; the message names the file, the field and the value."""


@dataclasses.dataclass(frozen=True)
class Colour:
    name: str
    rgb: tuple[int, int, int]
    hsv_low: tuple[int, int, int]
    hsv_high: tuple[int, int, int]
    chroma: float = 1.0      # how colourful it is in the lab's light, as a share of the most colourful
    #                          colour's (palette_calibrate measures it; the small-pole reader weighs by it)

    @property
    def bgr(self) -> tuple[int, int, int]:
        return self.rgb[2], self.rgb[1], self.rgb[0]


@dataclasses.dataclass(frozen=True)
class Palette:
    colours: tuple[Colour, ...]
    codes: dict[str, tuple[str, str, str]]     # kind -> (top, middle, bottom) colour names
    band_height: float                         # [m]
    radius: float                              # [m]
    base_height: float                         # [m]
    source: str = "<palette>"

    def colour(self, name: str) -> Colour:
        return next(c for c in self.colours if c.name == name)

    def kind_of(self, code: tuple[str, str, str]) -> str | None:
        for kind, c in self.codes.items():
            if c == code:
                return kind
        return None

    @property
    def pole_height(self) -> float:
        return 3 * self.band_height


def _triple(v: Any, lo: int, hi: int, where: str) -> tuple[int, int, int]:
    if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, int) and not isinstance(x, bool) for x in v)):
        raise PaletteError(f"{where}: expected three integers, got {v!r}")
    if not all(lo <= x <= hi for x in v):
        raise PaletteError(f"{where}: values must be in [{lo}, {hi}], got {v!r}")
    return v[0], v[1], v[2]


def _positive(d: dict, key: str, where: str, allow_zero: bool = False) -> float:
    v = d.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise PaletteError(f"{where}.{key}': expected a number, got {v!r}")
    if v < 0 or (v == 0 and not allow_zero):
        raise PaletteError(f"{where}.{key}': must be {'>=' if allow_zero else '>'} 0, got {v!r}")
    return float(v)


def parse_palette(doc: Any, src: str = "<palette>") -> Palette:
    if not isinstance(doc, dict):
        raise PaletteError(f"{src}: expected a mapping with colors/codes/pole, got {type(doc).__name__}")
    for k in doc:
        if k not in ("colors", "codes", "pole"):
            raise PaletteError(f"{src}: field {k!r}: unknown key (expected colors, codes, pole)")
    for k in ("colors", "codes", "pole"):
        if not isinstance(doc.get(k), dict) or not doc[k]:
            raise PaletteError(f"{src}: field {k!r}: missing or not a mapping")
    colours = []
    for name, c in doc["colors"].items():
        where = f"{src}: field 'colors.{name}"
        if not isinstance(c, dict) or not {"rgb", "hsv_low", "hsv_high"} <= set(c) <= \
                {"rgb", "hsv_low", "hsv_high", "chroma"}:
            raise PaletteError(f"{where}': expected keys rgb, hsv_low, hsv_high (and optionally chroma), got {c!r}")
        chroma = c.get("chroma", 1.0)
        if isinstance(chroma, bool) or not isinstance(chroma, (int, float)) or not 0.0 < chroma <= 1.0:
            raise PaletteError(f"{where}.chroma': expected a number in (0, 1], got {chroma!r}")
        low = _triple(c["hsv_low"], 0, 255, where + ".hsv_low'")
        high = _triple(c["hsv_high"], 0, 255, where + ".hsv_high'")
        if low[0] > 179 or high[0] > 179 or any(a > b for a, b in zip(low, high)):
            raise PaletteError(f"{where}': need hsv_low <= hsv_high and H <= 179, got {list(low)}..{list(high)}")
        colours.append(Colour(str(name), _triple(c["rgb"], 0, 255, where + ".rgb'"), low, high, float(chroma)))
    if len(colours) > 8:
        raise PaletteError(f"{src}: field 'colors': at most 8 colours (the detector packs them in a byte), "
                           f"got {len(colours)}")
    names = {c.name for c in colours}
    codes: dict[str, tuple[str, str, str]] = {}
    for kind, code in doc["codes"].items():
        where = f"{src}: field 'codes.{kind}'"
        if not (isinstance(code, list) and len(code) == 3):
            raise PaletteError(f"{where}: expected [TOP, MIDDLE, BOTTOM], got {code!r}")
        for band in code:
            if band not in names:
                raise PaletteError(f"{where}: unknown colour {band!r} (colours: {', '.join(sorted(names))})")
        if code[0] == code[1] or code[1] == code[2]:
            raise PaletteError(f"{where}: adjacent bands must differ, got {code!r}")
        t = (code[0], code[1], code[2])
        if t in codes.values():
            raise PaletteError(f"{where}: code {code!r} is already used by another kind")
        codes[str(kind)] = t
    missing = [k for k in KIND_NAMES[1:] if k not in codes]
    if missing:
        raise PaletteError(f"{src}: field 'codes': missing kind(s) {', '.join(missing)}")
    pole = doc["pole"]
    for k in pole:
        if k not in ("band_height", "radius", "base_height"):
            raise PaletteError(f"{src}: field 'pole.{k}': unknown key")
    return Palette(tuple(colours), codes, _positive(pole, "band_height", f"{src}: field 'pole"),
                   _positive(pole, "radius", f"{src}: field 'pole"),
                   _positive(pole, "base_height", f"{src}: field 'pole", allow_zero=True), src)


def blend_conflicts(palette: Palette, steps: int = 49) -> list[tuple[str, str, str, str]]:
    """(kind, upper colour, lower colour, third colour) for every pair of adjacent bands of
    a code whose boundary, blended as a lens blurs or a Bayer sensor demosaics it (a linear
    mix of the two RGB colours, at full and half brightness), falls into a third palette
    colour's HSV box: a strip of that colour then splits the code (MAGENTA over YELLOW
    blends through ORANGE)."""
    import cv2
    import numpy as np
    by_name = {c.name: c for c in palette.colours}
    t = np.linspace(0.02, 0.98, steps)[:, None]
    out = []
    for kind, code in palette.codes.items():
        for upper, lower in zip(code, code[1:]):
            a, b = (np.array(by_name[n].rgb, float) for n in (upper, lower))
            mix = np.concatenate([(1 - t) * a + t * b, 0.5 * ((1 - t) * a + t * b)])
            hsv = cv2.cvtColor(np.clip(mix[None, :, ::-1] + 0.5, 0, 255).astype(np.uint8), cv2.COLOR_BGR2HSV)[0]
            for c in palette.colours:
                if c.name in (upper, lower):
                    continue
                lo, hi = np.array(c.hsv_low), np.array(c.hsv_high)
                if np.any(np.all((hsv >= lo) & (hsv <= hi), axis=1)):
                    out.append((kind, upper, lower, c.name))
    return out


def load_palette(path: str | Path | None = None, warn: bool = True) -> Palette:
    """The palette at `path` (default: the one installed with roleswitch_robot); warns
    (PaletteWarning) of every code whose adjacent bands blend into a third colour."""
    p = Path(path) if path else DEFAULT_PALETTE
    pal = parse_palette(read_yaml(p, PaletteError), str(p))
    if warn:
        import warnings
        for kind, upper, lower, third in blend_conflicts(pal):
            warnings.warn(f"{p}: code {kind}: the boundary of {upper} and {lower} blends into {third} "
                          f"(a blurred image reads a {third} strip there); choose colours whose mix is no palette "
                          "colour", PaletteWarning, stacklevel=2)
    return pal


class PaletteWarning(UserWarning):
    """A palette that a real camera's blur can misread (blend_conflicts)."""
