"""``import volplot`` inside Blender: one module object per volplot module.

Blender imports the extension as ``bl_ext.<repository>.volplot`` and its library as
``bl_ext.<repository>.volplot.addon``. Scripts write ``import volplot`` and
``from volplot.transfer import TransferFunction``. Putting the package into
``sys.modules["volplot"]`` alone is not enough: ``import volplot.transfer`` would then load
the file a second time as a new module, whose classes fail every ``isinstance`` check
against the library's own. :class:`Alias` answers every ``volplot.*`` import with the
library's module itself, and :func:`install` / :func:`uninstall` put back whatever held
those names before (a ``volplot`` installed in Blender's Python, say).

>>> import sys, types
>>> real = types.ModuleType("real_pkg"); real.__path__ = []
>>> sys.modules["real_pkg"] = real
>>> sys.modules["real_pkg.part"] = part = types.ModuleType("real_pkg.part")
>>> alias = install("alias_pkg", real)
>>> import alias_pkg.part
>>> alias_pkg.part is part
True
>>> uninstall(alias)
>>> "alias_pkg" in sys.modules or "alias_pkg.part" in sys.modules
False
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys


class Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A meta-path finder and loader that makes ``<alias>.x`` the module ``<target>.x``."""

    def __init__(self, alias: str, package):
        self.alias = alias
        self.target = package.__name__
        self.package = package
        self.previous = {}

    def real_name(self, fullname: str) -> str | None:
        """``<target>.x`` for ``<alias>.x``, else None."""
        if fullname.startswith(self.alias + "."):
            return self.target + fullname[len(self.alias):]
        return None

    def find_spec(self, fullname, path=None, target=None):
        real = self.real_name(fullname)
        if real is None or (real not in sys.modules and importlib.util.find_spec(real) is None):
            return None
        return importlib.machinery.ModuleSpec(fullname, self, is_package=False)

    def create_module(self, spec):
        return None  # a placeholder; exec_module puts the real module in its place

    def exec_module(self, module):
        real = importlib.import_module(self.real_name(module.__name__))
        sys.modules[module.__name__] = real  # the import statement returns this object


def install(alias: str, package) -> Alias:
    """Make ``alias`` and every ``alias.*`` resolve to ``package`` and its modules."""
    finder = Alias(alias, package)
    for name in [n for n in sys.modules if n == alias or n.startswith(alias + ".")]:
        finder.previous[name] = sys.modules.pop(name)
    sys.modules[alias] = package
    sys.meta_path.insert(0, finder)
    return finder


def uninstall(finder: Alias) -> None:
    """Undo :func:`install`: remove the aliases and put back what held the names before."""
    if finder in sys.meta_path:
        sys.meta_path.remove(finder)
    prefix = finder.alias + "."
    for name in [n for n in sys.modules if n == finder.alias or n.startswith(prefix)]:
        del sys.modules[name]
    sys.modules.update(finder.previous)
    finder.previous = {}
