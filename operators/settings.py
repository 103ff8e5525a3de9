"""Each volplot volume's settings (Object ▸ volplot_settings): transfer function, label
classes, clipping and look. Stored in the .blend and undoable; every change rebuilds the
material at once through the library (volplot.tf_settings, volplot.retune), and edits
made to the material in the Shader Editor are read back (:func:`sync_from_materials`)."""

import warnings
from contextlib import contextmanager

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..addon import retune, tf_settings
from ..addon.colormaps import colormap_names
from ..addon.errors import VolplotError
from ..addon.node_tree import PROP_KEY, read_clips, read_material
from ..addon.presets import PRESETS as CT_PRESETS

_SOURCES = [("colormap", "Colormap", "A colormap with an opacity curve"),
            ("preset", "Preset", "A CT preset (Hounsfield units)"),
            ("labels", "Label Map", "One color per class"),
            ("custom", "Custom", "The material as edited by hand or by a script")]
_SCALES = [("linear", "Linear", "Colors spread evenly over the range"),
           ("log", "Log", "Colors spread evenly over the range's orders of magnitude"),
           ("symlog", "Symlog", "Logarithmic on both sides of zero, linear near it")]
OPACITY_ITEMS = [(k, label, desc) for k, (label, _, desc) in tf_settings.OPACITIES.items()]
_BELOW = [("none", "Off", "No threshold"), ("value", "Value", "Transparent below a value"),
          ("percentile", "Percentile", "Transparent below a percentile of the non-background "
           "voxels")]
CT_ITEMS = [(k, k.removeprefix("ct_").replace("_", " ").title(), (f.__doc__ or "").split("\n")[0])
       for k, f in CT_PRESETS.items()]
_MODES = [("emission", "Emission–Absorption", "The volume-rendering integral (checkable)"),
          ("lit", "Lit", "Light from a sun scattered by the volume (path traced)")]
_BACKGROUNDS = [("black", "Black", "A black background"),
                ("white", "White", "A white background"),
                ("transparent", "Transparent", "Film transparency (PNG/TIFF alpha)")]
#: Background names as the library takes them (linear RGB or "transparent").
BACKGROUND_VALUES = {"black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0),
                     "transparent": "transparent"}

#: Tooltips shared by the settings and the operators that take the same choices.
CT_TIP = "A CT transfer function (Hounsfield units)"
CMAP_TIP = "Any colormap name (matplotlib, cmocean, colorcet, …)"
OPACITY_TIP = "The opacity curve over the value range"

_quiet = 0  # > 0 while settings are filled in by code: no material rebuilds


@contextmanager
def quiet():
    """Assign settings without rebuilding the material."""
    global _quiet
    _quiet += 1
    try:
        yield
    finally:
        _quiet -= 1


#: Colormaps offered as swatches (the search field finds every other one).
SWATCHES = ("viridis", "magma", "inferno", "plasma", "cividis", "turbo", "gray", "bone", "hot",
            "fire", "thermal", "haline", "ice", "deep", "batlow", "Blues", "Greens",
            "Oranges", "YlGnBu", "coolwarm", "RdBu", "seismic", "Spectral", "twilight")
_swatch_items: list = []  # Blender needs the enum items kept alive


def _cmap_swatches(self, context):
    from ..panels.previews import swatch_icon

    _swatch_items[:] = [(n, n, f"The {n} colormap", swatch_icon(n, square=True), i)
                        for i, n in enumerate(SWATCHES)]
    return _swatch_items


def _cmap_picked(self, context):
    if not _quiet:
        self.cmap = self.cmap_pick  # the search field's update rebuilds


def cmap_search(self, context, edit_text):
    text = edit_text.lower()
    return [n for n in colormap_names() if text in n.lower()]


def apply(obj) -> None:
    """Rebuild ``obj``'s material from its settings; a refused setting is shown in the
    panel (``error``) and the material stays as it was."""
    s = obj.volplot_settings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            tf = None if s.source == "custom" else tf_settings.build(as_settings(s),
                                                                     retune.summary(obj))
            retune.retune(obj, tf, unit_distance=s.unit_distance, clip_box=clip_box(obj),
                          clip_planes=clip_planes(obj), mode=s.mode)
        except VolplotError as exc:
            s.error = str(exc)
            return
    s.error = ""
    s.warning = str(caught[-1].message) if caught else ""


def _changed(self, context):
    if not _quiet:
        apply(self.id_data)


def _tf_changed(self, context):
    """A colormap-side setting changed: the TF is a colormap again."""
    if _quiet:
        return
    with quiet():
        if self.source != "colormap":
            self.source = "colormap"
        _match_swatch(self)
    apply(self.id_data)


def _match_swatch(s) -> None:
    """Show the picker's swatch of the colormap in use, when it has one."""
    if s.cmap in SWATCHES and s.cmap_pick != s.cmap:
        s.cmap_pick = s.cmap


#: The properties that mirror a TFSettings field of the same name (classes aside).
_TF_FIELDS = ("source", "cmap", "reverse", "vmin", "vmax", "scale", "linthresh", "opacity",
              "strength", "below", "below_value", "below_percentile", "unit_distance",
              "preset", "label_alpha")


def as_settings(s) -> tf_settings.TFSettings:
    """The library's TFSettings of a property group."""
    return tf_settings.TFSettings(
        **{name: getattr(s, name) for name in _TF_FIELDS},
        classes=[tf_settings.LabelClass(c.value, c.name, tuple(c.color), c.visible)
                 for c in s.classes])


def fill(obj, settings: tf_settings.TFSettings) -> None:
    """Set ``obj``'s properties from TFSettings (no rebuild)."""
    s = obj.volplot_settings
    with quiet():
        for name in _TF_FIELDS:
            setattr(s, name, getattr(settings, name))
        _match_swatch(s)
        s.classes.clear()
        for c in settings.classes:
            item = s.classes.add()
            item.value, item.name, item.color, item.visible = (
                c.value, c.name or f"class {c.value}", c.color, c.visible)


def clip_box(obj):
    """The world clip box of the settings' per-axis fractions, or None when off."""
    s = obj.volplot_settings
    if not s.use_clip_box:
        return None
    lo, hi = retune.summary(obj)["bounds"]
    f0, f1 = list(s.clip_min), list(s.clip_max)
    return (tuple(a + f * (b - a) for a, b, f in zip(lo, hi, f0)),
            tuple(a + f * (b - a) for a, b, f in zip(lo, hi, f1)))


def clip_planes(obj):
    """(point, normal) of each clip-plane empty: its location and its local +Z (the side
    it points to is kept)."""
    planes = []
    for item in obj.volplot_settings.clip_planes:
        e = item.empty
        if e is None:
            continue
        m = e.matrix_world
        normal = (m.col[2].xyz).normalized()
        planes.append((tuple(m.translation), tuple(normal)))
    return tuple(planes)


class VolplotLabelClass(bpy.types.PropertyGroup):
    """One class of a label map."""

    value: IntProperty(name="Value", description="The class's value in the label grid")
    name: StringProperty(name="Name", default="", description="The class's name")
    color: FloatVectorProperty(name="Color", subtype="COLOR_GAMMA", size=3, min=0.0,
                               max=1.0, default=(1.0, 1.0, 1.0), update=_changed,
                               description="The class's color")
    visible: BoolProperty(name="Visible", default=True, update=_changed,
                         description="Show this class (hidden classes are transparent)")


class VolplotClipPlane(bpy.types.PropertyGroup):
    """A clip plane: an empty whose +Z points to the side kept."""

    empty: PointerProperty(name="Empty", type=bpy.types.Object, update=_changed,
                           description="The empty whose +Z arrow points to the side kept")


class VolplotObjectSettings(bpy.types.PropertyGroup):
    """What the volplot panels edit for one volume."""

    source: EnumProperty(name="Source", items=_SOURCES, default="colormap", update=_changed,
                         description="Where the transfer function comes from")
    cmap: StringProperty(name="Colormap", default="viridis", search=cmap_search,
                         update=_tf_changed, description=CMAP_TIP)
    cmap_pick: EnumProperty(name="Colormaps", items=_cmap_swatches, update=_cmap_picked,
                            description="Pick a colormap by its swatch")
    reverse: BoolProperty(name="Reverse", update=_tf_changed,
                          description="Run the colormap from top to bottom")
    vmin: FloatProperty(name="Min", update=_tf_changed, precision=4,
                        description="The value at the colormap's bottom")
    vmax: FloatProperty(name="Max", default=1.0, update=_tf_changed, precision=4,
                        description="The value at the colormap's top")
    scale: EnumProperty(name="Scale", items=_SCALES, default="linear", update=_tf_changed,
                        description="How values map onto the colormap")
    linthresh: FloatProperty(name="Linear Below", default=1.0, min=1e-12, update=_tf_changed,
                             description="symlog: linear within ±this value")
    opacity: EnumProperty(name="Opacity", items=OPACITY_ITEMS, default="default",
                          update=_tf_changed, description=OPACITY_TIP)
    strength: FloatProperty(name="Strength", default=1.0, min=0.0, max=1.0,
                            subtype="FACTOR", update=_changed,
                            description="Multiplies the opacity curve")
    below: EnumProperty(name="Transparent Below", items=_BELOW, default="none",
                        update=_tf_changed, description="Hide the values below a threshold")
    below_value: FloatProperty(name="Value", update=_tf_changed, precision=4,
                               description="Values below this are transparent")
    below_percentile: FloatProperty(name="Percentile", default=50.0, min=0.0, max=100.0,
                                    subtype="PERCENTAGE", update=_tf_changed,
                                    description="Values below this percentile of the "
                                                "non-background voxels are transparent")
    unit_distance: FloatProperty(name="Unit Distance", default=1.0, min=1e-9, soft_min=1e-6,
                                 update=_changed, precision=4,
                                 description="Depth over which an opacity α leaves 1 − α "
                                             "of the light (smaller: more opaque)")
    preset: EnumProperty(name="CT Preset", items=CT_ITEMS, default="ct_bone", update=_changed,
                         description=CT_TIP)
    classes: CollectionProperty(type=VolplotLabelClass)
    active_class: IntProperty(name="Active Class", description="The class selected in the list")
    label_alpha: FloatProperty(name="Class Opacity", default=1.0, min=0.0, max=1.0,
                               subtype="FACTOR", update=_changed,
                               description="The opacity of every shown class")
    use_clip_box: BoolProperty(name="Clip Box", update=_changed,
                               description="Show only the part of the volume inside a box")
    clip_min: FloatVectorProperty(name="From", size=3, min=0.0, max=1.0, default=(0, 0, 0),
                                  subtype="XYZ", update=_changed,
                                  description="Box start, as a fraction of the grid per axis")
    clip_max: FloatVectorProperty(name="To", size=3, min=0.0, max=1.0, default=(1, 1, 1),
                                  subtype="XYZ", update=_changed,
                                  description="Box end, as a fraction of the grid per axis")
    clip_planes: CollectionProperty(type=VolplotClipPlane)
    mode: EnumProperty(name="Shading", items=_MODES, default="emission", update=_changed,
                       description="How the volume is shaded")
    background: EnumProperty(name="Background", items=_BACKGROUNDS, default="black",
                             description="Background of Check and Export Figure renders")
    error: StringProperty(name="Error", options={"SKIP_SAVE"},
                          description="Why the last change was refused")
    warning: StringProperty(name="Warning", options={"SKIP_SAVE"},
                            description="What the last change warned about")


def is_plot(obj) -> bool:
    """Whether ``obj`` is a volplot volume."""
    return obj is not None and obj.type == "VOLUME" and PROP_KEY in obj


@bpy.app.handlers.persistent
def sync_from_materials(scene, depsgraph):
    """depsgraph handler: a volplot material edited by hand becomes a "custom" transfer
    function, its range and unit distance read back into the settings; a moved clip-plane
    empty moves its plane, a deleted one removes it."""
    materials = depsgraph.id_type_updated("MATERIAL")
    moved = {u.id.original.name for u in depsgraph.updates
             if isinstance(u.id, bpy.types.Object) and u.is_updated_transform}
    for obj in scene.objects:
        if not is_plot(obj):
            continue
        edit = retune.hand_edit(obj) if materials else None
        if edit:
            _read_back(obj, edit)
        planes = obj.volplot_settings.clip_planes
        if (moved and any(i.empty and i.empty.name in moved for i in planes)) or (
                len(planes) and len(clip_planes(obj)) != len(
                    read_clips(obj.data.materials[0])[0])):  # an empty was deleted
            apply(obj)


def _read_back(obj, edit: str) -> None:
    material = obj.data.materials[0]
    try:
        tf, ud, _ = read_material(material)
    except VolplotError:
        return
    s = obj.volplot_settings
    with quiet():
        if edit == "ramps" and s.source != "labels":
            s.source = "custom"
        s.vmin, s.vmax, s.unit_distance = tf.vmin, tf.vmax, ud
    retune.remember_ramps(material)


CLASSES = (VolplotLabelClass, VolplotClipPlane, VolplotObjectSettings)


def register():
    """Attach the settings to every object and watch for hand edits."""
    bpy.types.Object.volplot_settings = PointerProperty(type=VolplotObjectSettings)
    bpy.app.handlers.depsgraph_update_post.append(sync_from_materials)


def unregister():
    """Remove what :func:`register` added."""
    if sync_from_materials in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(sync_from_materials)
    del bpy.types.Object.volplot_settings
