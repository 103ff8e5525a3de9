"""Length units in one spelling, whatever a file or a user writes ("um", "micron" → µm).

>>> unit_name("micrometre"), unit_name("pixel")
('µm', '')
"""

from __future__ import annotations

_UNITS = {
    "µm": ("um", "µm", "\u03bcm", "micron", "microns", "micrometer", "micrometre", "\\u00b5m"),
    "nm": ("nm", "nanometer", "nanometre"), "mm": ("mm", "millimeter", "millimetre"),
    "cm": ("cm", "centimeter", "centimetre"), "m": ("m", "meter", "metre"),
    "Å": ("å", "a", "angstrom", "ångström"), "pm": ("pm", "picometer", "picometre"),
}


def unit_name(text) -> str:
    """A length unit in one spelling (µm, nm, mm, cm, m, Å); other text is kept as given
    ("pixel", "none" and "unknown" mean no unit)."""
    raw = str(text or "").strip()
    low = raw.lower()
    for name, spellings in _UNITS.items():
        if low in spellings or raw == name:
            return name
    return "" if low in ("unknown", "pixel", "none") else str(text or "")
