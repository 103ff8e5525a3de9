"""The volplot version (kept equal to blender_manifest.toml's by a test)."""

__version__ = "0.1.0"
