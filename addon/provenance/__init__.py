"""Provenance sidecars: every output records how it was made, so that it can be remade.

A :class:`Recipe` (``recipe``) holds the input (``inputs``: a file or folder with its size
and SHA-256, an expression, or the hash of an in-memory array), the transfer function, the
camera, the render settings, the figure layout, the software versions and a UTC timestamp.
``fig.pdf`` gets the sidecar ``fig.pdf.json`` (``sidecar``: :func:`sidecar_path`), written
atomically and validated when read (``schema``); PNG files can also carry the recipe in a
``tEXt`` chunk named ``volplot`` (``embedded``: :func:`embed_png`), and PDF/SVG figures in
their ``Keywords`` metadata (:func:`pdf_metadata`).

Input paths are stored relative to the sidecar's folder (so a project folder holding data
and figures can move) and also absolute (so the figures alone can move);
:func:`resolve_input` tries both and checks that the input is still the same bytes.

>>> import pathlib, tempfile
>>> from volplot.camera import Camera
>>> from volplot.render_settings import preset
>>> from volplot.transfer import TransferFunction
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> recipe = Recipe(describe_input("x*y*z", folder, bounds=((-1, 1),) * 3, shape=(8, 8, 8)),
...                 TransferFunction.from_colormap("viridis", vmin=0, vmax=1),
...                 Camera(position=(0, -5, 0)), preset("check"))
>>> write_sidecar(folder / "fig.png", recipe).name
'fig.png.json'
>>> back = read_sidecar(folder / "fig.png")
>>> back == recipe, matches(back, recipe), back.remakeable
(True, True, True)
"""

from .embedded import (
           METADATA_KEY,
           PNG_KEY,
           embed_png,
           pdf_metadata,
           png_text_chunks,
           read_png_recipe,
)
from .inputs import CHUNK, describe_input, file_sha256, resolve_input
from .recipe import Recipe, matches, versions
from .schema import SCHEMA
from .sidecar import read_sidecar, sidecar_path, write_sidecar

__all__ = ["CHUNK", "METADATA_KEY", "PNG_KEY", "SCHEMA", "Recipe", "describe_input",
           "embed_png", "file_sha256", "matches", "pdf_metadata", "png_text_chunks",
           "read_png_recipe", "read_sidecar", "resolve_input", "sidecar_path", "versions",
           "write_sidecar"]
