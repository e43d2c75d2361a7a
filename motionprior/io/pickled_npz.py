"""``.npz`` files whose members hold pickled Python objects (VideoPose3D's 2D keypoints), read
without running arbitrary code.

``np.load(..., allow_pickle=True)`` runs whatever a pickle asks for, so a downloaded file could
execute code. Here a pickle may only build numpy arrays, dtypes and scalars, with lists, dicts,
strings and numbers; anything else is refused with a clear error.
"""

from __future__ import annotations

import importlib
import pickle
import zipfile
from pathlib import Path

import numpy as np

from ..errors import MotionPriorError

#: ``(module, name)`` a pickle may load: numpy's array, dtype and scalar builders.
_ALLOWED = {
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
}


class _ArraysOnly(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        if (module, name) not in _ALLOWED:
            raise MotionPriorError(f"a pickled member asks for {module}.{name}; only numpy arrays, lists, dicts, "
                                   "strings and numbers are read")
        for mod in (module.replace("numpy.core.", "numpy._core."), module.replace("numpy._core.", "numpy.core.")):
            try:
                return getattr(importlib.import_module(mod), name)
            except (ImportError, AttributeError):
                continue
        raise MotionPriorError(f"this numpy cannot build {module}.{name}")


def _member(f, where: str):
    version = np.lib.format.read_magic(f)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
    else:
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
    if not dtype.hasobject:
        count = int(np.prod(shape))
        data = np.frombuffer(f.read(count * dtype.itemsize), dtype=dtype, count=count)
        return data.reshape(shape, order="F" if fortran else "C")
    try:  # latin1: pickles written by Python 2 (Detectron) hold byte strings
        return _ArraysOnly(f, encoding="latin1").load()
    except MotionPriorError as exc:
        raise MotionPriorError(f"{where}: {exc}") from None
    except Exception as exc:  # a damaged pickle can fail in many ways
        raise MotionPriorError(f"{where}: not a readable pickled array ({type(exc).__name__}: {exc})") from None


def read_npz(path: str | Path) -> dict:
    """Every member of an ``.npz`` file, pickled ones included (numpy objects only).

    Args:
        path: the ``.npz`` file.

    Returns:
        ``{member name: value}``: an array, or for a pickled 0-d object array (a dict saved with
        ``np.savez``) the 0-d object array itself (``.item()`` gives the dict).

    Example:
        >>> import os, tempfile
        >>> p = os.path.join(tempfile.mkdtemp(), "a.npz")
        >>> np.savez(p, positions_2d={"clip": {"custom": [np.zeros((2, 17, 2))]}}, fps=np.array(30.0))
        >>> d = read_npz(p)
        >>> d["positions_2d"].item()["clip"]["custom"][0].shape, float(d["fps"])
        ((2, 17, 2), 30.0)
    """
    path = Path(path)
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file")
    try:
        with zipfile.ZipFile(path) as z:
            out = {}
            for name in z.namelist():
                if not name.endswith(".npy"):
                    continue
                with z.open(name) as f:
                    out[name[:-4]] = _member(f, f"{path}, {name}")
            return out
    except MotionPriorError:
        raise
    except zipfile.BadZipFile as exc:
        raise MotionPriorError(f"{path}: not an .npz file ({exc})") from None
    except ValueError as exc:  # a damaged .npy header
        raise MotionPriorError(f"{path}: not a readable .npz file ({exc})") from None
