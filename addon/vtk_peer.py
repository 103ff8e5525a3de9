"""The same Volume, TransferFunction and Camera rendered by VTK (through PyVista), for
cross-checks and benchmarks. Needs ``pyvista``; nothing else in volplot imports this module.

Matching VTK honestly: VTK integrates only the box of the voxel centres, so it gets the array
padded with one background voxel on each side (its field and box are then volplot's dilated
box with the fall-off); the opacity unit distance is the TF's; colours go to VTK as linear
RGB numbers (VTK blends the numbers it is given, with no colour-space conversion), so its
8-bit output is to be compared with volplot's *linear* values scaled by 255.

>>> from volplot import Camera, TransferFunction, Volume
>>> volume = Volume.from_expression("exp(-4*(x*x + y*y + z*z))", ((-1, 1),) * 3, (16,) * 3)
>>> tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1)
>>> peer = VTKPeer(volume, tf, Camera.frame(volume.bounds, resolution=(32, 32)), step=0.05)
>>> seconds, rgb8 = peer.render()
>>> rgb8.shape, rgb8.dtype.name
((32, 32, 3), 'uint8')
>>> peer.close()
"""

from __future__ import annotations

import time

import numpy as np

from .errors import VolplotError

#: Samples of the transfer function handed to VTK's piecewise-linear functions.
TF_SAMPLES = 256


class VTKPeer:
    """A PyVista off-screen plotter set up like a volplot scene; ``threads`` caps the
    fixed-point mapper's threads (VTK takes every core otherwise), so that a benchmark
    gives VTK and the caster the same number."""

    def __init__(self, volume, tf, camera, step: float, mapper: str = "fixed_point",
                 threads: int | None = None):
        try:
            import pyvista as pv
            import vtk
        except ImportError:
            raise VolplotError("the VTK peer needs pyvista (pip install pyvista==0.49.0 vtk"
                               "==9.7.2 with numpy<2)") from None
        ud = tf.unit_distance or volume.default_unit_distance
        padded = np.pad(volume.array().astype(np.float32), 1,
                        constant_values=np.float32(volume.background))
        grid = pv.ImageData(dimensions=padded.shape, spacing=volume.spacing,
                            origin=tuple(np.subtract(volume.origin, volume.spacing)))
        grid.point_data["f"] = padded.ravel(order="F")  # VTK runs x fastest
        self.plotter = pl = pv.Plotter(off_screen=True, window_size=tuple(camera.resolution))
        pl.set_background("black")
        actor = pl.add_volume(grid, scalars="f", mapper=mapper, show_scalar_bar=False)
        ctf, otf = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
        values, rgb, alpha = tf.lut(TF_SAMPLES)
        for s, c, a in zip(values, rgb, alpha):
            ctf.AddRGBPoint(float(s), *(float(v) for v in c))
            otf.AddPoint(float(s), float(a))
        prop = actor.prop
        prop.SetColor(ctf)
        prop.SetScalarOpacity(otf)
        prop.SetScalarOpacityUnitDistance(float(ud))
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        if threads is not None and hasattr(actor.mapper, "SetNumberOfThreads"):
            actor.mapper.SetNumberOfThreads(int(threads))
        actor.mapper.SetAutoAdjustSampleDistances(False)
        actor.mapper.SetSampleDistance(float(step))
        vc = pl.camera
        vc.SetPosition(*camera.position)
        vc.SetFocalPoint(*camera.target)
        vc.SetViewUp(*camera.up)
        if camera.projection == "ORTHO":
            vc.SetParallelProjection(True)
            vc.SetParallelScale(camera.ortho_scale * camera.resolution[1]
                                / camera.resolution[0] / 2)
        else:
            vc.SetViewAngle(float(np.degrees(camera.fov_y)))
        vc.SetClippingRange(camera.clip_start, camera.clip_end)
        self.render()  # the first frame builds VTK's own tables

    def render(self) -> tuple[float, np.ndarray]:
        """(seconds, (H, W, 3) uint8 image, row 0 at the top)."""
        t = time.perf_counter()
        self.plotter.render()
        img = self.plotter.screenshot(return_img=True)
        return time.perf_counter() - t, img[..., :3]

    def close(self) -> None:
        """Release the render window."""
        self.plotter.close()
