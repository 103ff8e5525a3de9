"""Errors volplot raises: a subclass per kind of failure; messages name the input and the fix."""


class VolplotError(Exception):
    """Base class of every error volplot raises on purpose."""


class VolumeError(VolplotError, ValueError):
    """An array, function or volume that cannot become a grid as given."""


class ExpressionError(VolplotError, ValueError):
    """An expression refused by the whitelist parser."""


class TransferFunctionError(VolplotError, ValueError):
    """A transfer function, colormap or preset that is invalid."""


class VDBError(VolplotError, OSError):
    """An OpenVDB file or module problem."""


class CameraError(VolplotError, ValueError):
    """A camera that cannot be built as given (degenerate view, unknown option)."""


class SceneError(VolplotError, RuntimeError):
    """A Blender scene that cannot be built or read back as asked."""


class RenderError(VolplotError, RuntimeError):
    """A render that failed or produced no image."""


class ReaderError(VolplotError, ValueError):
    """A file that cannot be read as a volume: missing, unsupported, corrupt or ambiguous."""


class WriteError(VolplotError, OSError):
    """A file that could not be written whole (full disk, read-only folder, no permission);
    the file it was to replace is left as it was."""


class ProvenanceError(VolplotError, ValueError):
    """A provenance sidecar or embedded recipe that is missing, malformed or from a newer
    volplot, or an input that changed since the output was made."""
