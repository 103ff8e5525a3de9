"""What the operators share: error reporting, and adopting a new plot in the UI."""

from ..addon import data_summary, retune, tf_settings, viewport
from ..addon.errors import VolplotError
from . import settings

#: Errors that are the user's input, reported as they are; others say they are a bug.
_USER_ERRORS = (VolplotError, OSError, ValueError)


def guarded(op, fn, *args):
    """``fn(*args)``, or {'CANCELLED'} with the error reported on ``op``."""
    try:
        return fn(*args)
    except _USER_ERRORS as exc:
        op.report({"ERROR"}, str(exc))
    except Exception as exc:  # a bug: say what and where, keep Blender running
        op.report({"ERROR"}, f"volplot failed: {type(exc).__name__}: {exc} (please report "
                             "this with the file that caused it)")
    return {"CANCELLED"}


def output_resolution(scene) -> tuple[int, int]:
    """The scene's output size (Output Properties, percentage applied): UI plots are
    framed for what F12 renders."""
    r = scene.render
    return (max(1, r.resolution_x * r.resolution_percentage // 100),
            max(1, r.resolution_y * r.resolution_percentage // 100))


def opacity_spec(name: str):
    """The plot() opacity of an opacity preset name ("default": the default look)."""
    return None if name == "default" else tf_settings.OPACITIES[name][1]


EXACT_COLORS = ("Exact Colors", "Set the scene's view transform to Standard so the "
                "viewport shows the colormap's own colors (AgX and Filmic tone-map them)")


def adopt(op, context, plot, cmap: str, opacity: str, below: float | None = None,
          summary: dict | None = None) -> set:
    """Give a new plot its panel settings (``below``: the "transparent below" percentile
    it was made with) and show it in the 3D views; report what the views' settings
    became."""
    obj = plot.object
    summary = summary or data_summary.summarize(plot.volume)
    obj[retune.SUMMARY_KEY] = data_summary.dumps(summary)
    labels = ([(v, f"class {v}") for v in summary["labels"]] if summary["labels"] is not None
              else None)
    s = tf_settings.for_plot(plot.tf, plot.unit_distance, cmap, labels)
    s.opacity = opacity
    if below is not None:
        s.below, s.below_percentile = "percentile", below
    settings.fill(obj, s)  # they describe the material plot() made (culled grid kept)
    retune.remember_ramps(obj.data.materials[0])
    changed = viewport.show(obj, context, exact_colors=op.exact_colors)
    note = f"; set {', '.join(changed)}" if changed else ""
    op.report({"INFO"}, f"volplot: plotted {obj.name!r} ({_size(plot.volume)}){note}")
    return {"FINISHED"}


def _size(volume) -> str:
    lo, hi = volume.bounds
    ext = " × ".join(f"{b - a:.3g}" for a, b in zip(lo, hi))
    return f"{'×'.join(map(str, volume.shape))} voxels, {ext} {volume.units or 'units'}"


def active_plot(context):
    """The active object when it is a volplot volume, else None."""
    obj = context.active_object
    return obj if settings.is_plot(obj) else None


def redraw(context) -> None:
    """Redraw every area (panels show new values at once)."""
    for area in (context.screen.areas if context.screen else ()):
        area.tag_redraw()

