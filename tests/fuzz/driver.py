"""Run one fuzz target under atheris/libFuzzer (tools/fuzz.py runs them all):

    python tests/fuzz/driver.py TARGET [libFuzzer flags] CORPUS_FOLDER   # fuzz
    python tests/fuzz/driver.py TARGET out/fuzz/.../exception-...        # replay one input

Empty corpus folders get the target's seeds first. The contract: every input succeeds or
raises a VolplotError (warnings are fine). Any other exception is a finding: written once per
(type, innermost volplot line) to ``$VOLPLOT_FUZZ_OUT`` (default out/fuzz/TARGET) as
``exception-<hash>`` (the input) and ``.txt`` (the traceback), and fuzzing goes on. Crashes,
hangs (``-timeout``) and memory (``-rss_limit_mb``) are libFuzzer's: it writes ``crash-``,
``timeout-`` or ``oom-`` files under ``-artifact_prefix`` and stops.
"""

import hashlib
import importlib
import os
import sys
import traceback
import warnings
from pathlib import Path

import atheris

os.environ.setdefault("VOLPLOT_MAX_VOXELS", "4e6")
TARGET = sys.argv.pop(1)
#: Format libraries instrumented with volplot, so their branches guide the mutations too.
LIBRARIES = {"nifti": ["nibabel"], "dicom": ["pydicom"], "tiff": ["tifffile"],
             "nrrd": ["nrrd"], "mrc": ["mrcfile"], "hdf5": ["h5py"], "zarr": ["zarr"]}

READER = "volplot.expression" if TARGET == "expression" else f"volplot.readers.{TARGET}"

with atheris.instrument_imports(include=["volplot", *LIBRARIES.get(TARGET, [])]):
    import targets  # imports volplot

    for module in (*LIBRARIES.get(TARGET, []), READER, "volplot.gridfunc"):
        importlib.import_module(module)

import seeds  # noqa: E402  (after the instrumented imports)

import volplot  # noqa: E402
from volplot.errors import VolplotError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(os.environ.get("VOLPLOT_FUZZ_OUT", ROOT / "out" / "fuzz" / TARGET))
PACKAGE = str(Path(volplot.__file__).parent)
FEED = targets.TARGETS[TARGET]
_seen: set[str] = set()


def test_one_input(data: bytes) -> None:
    try:
        FEED(data)
    except VolplotError:
        pass
    except Exception as exc:  # anything else breaks the contract
        _record(data, exc)


def _record(data: bytes, exc: Exception) -> None:
    """Keep the first input of each kind of unexpected exception."""
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if f.filename.startswith(PACKAGE)]
    where = (ours or frames)[-1]
    signature = f"{type(exc).__name__} at {where.filename}:{where.lineno}"
    if signature in _seen:
        return
    _seen.add(signature)
    text = "".join(traceback.format_exception(exc))
    name = f"exception-{hashlib.sha1(signature.encode()).hexdigest()[:12]}"
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / name).write_bytes(data)
    (OUT / f"{name}.txt").write_text(f"{signature}: {exc}\n\n{text}")
    print(f"volplot-fuzz finding {OUT / name}: {signature}\n{text}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    warnings.simplefilter("ignore")
    for arg in sys.argv[1:]:
        if not arg.startswith("-") and Path(arg).is_dir() and not any(Path(arg).iterdir()):
            seeds.write(TARGET, arg)
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()
