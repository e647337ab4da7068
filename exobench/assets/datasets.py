"""Readers for the image datasets of the literature, from a user's own copy.

* STL-10 binary (``stl10_binary/{train,test,unlabeled}_X.bin``): 96x96x3 images
  stored as column-major colour planes, memory-mapped (the unlabeled file is 2.7 GB).
  Splits: train = unlabeled + train (105,000 images), eval = test (8,000).
* CIFAR-10 python batches (``cifar-10-batches-py/data_batch_{1..5}``, ``test_batch``):
  read with a restricted unpickler that accepts only the NumPy types such a batch
  holds, so a dataset file can never run code. Splits: train = data batches, eval = test.
"""

from __future__ import annotations

import io
import pickle
from functools import lru_cache
from pathlib import Path
from typing import ClassVar

import numpy as np

from exobench.assets.base import ImageSource, check_split
from exobench.errors import AssetError

STL10_SIDE = 96
STL10_FILES = {"train": ("unlabeled_X.bin", "train_X.bin"), "eval": ("test_X.bin",)}
STL10_LICENCE = "STL-10 terms (images from ImageNet; research use)"
STL10_ORIGIN = "Coates, Lee, Ng (2011), https://cs.stanford.edu/~acoates/stl10/"

CIFAR_FILES = {"train": tuple(f"data_batch_{i}" for i in range(1, 6)), "eval": ("test_batch",)}
CIFAR_LICENCE = "CIFAR-10 terms (from the 80 Million Tiny Images; research use)"
CIFAR_ORIGIN = "Krizhevsky (2009), https://www.cs.toronto.edu/~kriz/cifar.html"


def _dataset_root(root: str | Path, files: dict[str, tuple[str, ...]], subdir: str, what: str) -> Path:
    """``root`` itself or ``root/subdir``, whichever holds any of the dataset's files."""
    root = Path(root).expanduser()
    names = tuple(f for group in files.values() for f in group)
    if not root.exists():
        raise AssetError(
            f"{what} folder {root} does not exist (expected {subdir}/ with {', '.join(names[:3])}, ...)"
        )
    for base in (root, root / subdir):
        if any((base / n).is_file() for n in names):
            return base
    raise AssetError(
        f"{root} holds none of {', '.join(names)} (nor does {root / subdir}): "
        "point the source at the folder with them"
    )


class STL10(ImageSource):
    """STL-10 from its binary files, memory-mapped."""

    name = "stl10"
    min_scale = 1.0
    flip = False

    def __init__(self, root: str | Path):
        self.root = _dataset_root(root, STL10_FILES, "stl10_binary", "STL-10")
        self._maps: dict[str, np.memmap] = {}

    def _map(self, filename: str) -> np.memmap:
        if filename not in self._maps:
            path = self.root / filename
            size = path.stat().st_size
            if size % (3 * STL10_SIDE * STL10_SIDE):
                raise AssetError(
                    f"{path} is not an STL-10 image file: its size {size} is not a multiple of 96*96*3"
                )
            self._maps[filename] = np.memmap(path, dtype=np.uint8, mode="r").reshape(
                -1, 3, STL10_SIDE, STL10_SIDE
            )
        return self._maps[filename]

    def _files(self, split: str) -> list[str]:
        files = [f for f in STL10_FILES[check_split(split)] if (self.root / f).is_file()]
        if not files:
            raise AssetError(f"{self.root} has no STL-10 {split} images ({' or '.join(STL10_FILES[split])})")
        return files

    def items(self, split: str) -> list[str]:
        return [
            f"{f.removesuffix('_X.bin')}/{i:06d}"
            for f in self._files(split)
            for i in range(len(self._map(f)))
        ]

    def count(self, split: str) -> int:
        return sum(len(self._map(f)) for f in self._files(split))

    def load(self, item: str) -> np.ndarray:
        part, index = item.split("/")
        planes = self._map(f"{part}_X.bin")[int(index)]
        return np.ascontiguousarray(planes.transpose(2, 1, 0))  # column-major planes -> HWC

    def licence(self, item: str) -> tuple[str, str]:
        return STL10_LICENCE, STL10_ORIGIN


class RestrictedUnpickler(pickle.Unpickler):
    """Unpickles only what a CIFAR batch holds: builtins containers and NumPy arrays."""

    ALLOWED: ClassVar[set[tuple[str, str]]] = {
        ("numpy.core.multiarray", "_reconstruct"),
        ("numpy._core.multiarray", "_reconstruct"),
        ("numpy", "ndarray"),
        ("numpy", "dtype"),
        ("_codecs", "encode"),  # Python 3 pickles bytes so at protocol 2: text to bytes, nothing else
        ("numpy.core.numeric", "_frombuffer"),  # protocol 5: an array from a buffer
        ("numpy._core.numeric", "_frombuffer"),
    }

    def find_class(self, module: str, name: str):
        if (module, name) in self.ALLOWED:
            return super().find_class(module, name)
        raise AssetError(
            f"refused to unpickle {module}.{name}: a dataset file may hold only arrays and lists"
        )


def safe_load_pickle(data: bytes) -> object:
    """Unpickle ``data`` with :class:`RestrictedUnpickler` (Python 2 pickles too)."""
    try:
        return RestrictedUnpickler(io.BytesIO(data), encoding="bytes").load()
    except AssetError:
        raise
    except Exception as err:
        raise AssetError(f"not a readable pickle: {err}") from None


class CIFAR10(ImageSource):
    """CIFAR-10 from its python batches, decoded without executing anything."""

    name = "cifar10"
    min_scale = 1.0
    flip = False

    def __init__(self, root: str | Path):
        self.root = _dataset_root(root, CIFAR_FILES, "cifar-10-batches-py", "CIFAR-10")
        self._batch = lru_cache(maxsize=2)(self._read_batch)

    def _read_batch(self, name: str) -> np.ndarray:
        path = self.root / name
        batch = safe_load_pickle(path.read_bytes())
        key = b"data" if isinstance(batch, dict) and b"data" in batch else "data"
        if not isinstance(batch, dict) or key not in batch:
            raise AssetError(f"{path} is not a CIFAR-10 batch (no 'data' entry)")
        data = np.asarray(batch[key], dtype=np.uint8)
        if data.ndim != 2 or data.shape[1] != 3072:
            raise AssetError(f"{path}: expected data of shape (N, 3072), got {data.shape}")
        return data.reshape(-1, 3, 32, 32).transpose(0, 2, 3, 1)

    def items(self, split: str) -> list[str]:
        files = [f for f in CIFAR_FILES[check_split(split)] if (self.root / f).is_file()]
        if not files:
            raise AssetError(f"{self.root} has no CIFAR-10 {split} batches ({', '.join(CIFAR_FILES[split])})")
        return [f"{f}/{i:05d}" for f in files for i in range(len(self._batch(f)))]

    def load(self, item: str) -> np.ndarray:
        name, index = item.split("/")
        return np.ascontiguousarray(self._batch(name)[int(index)])

    def licence(self, item: str) -> tuple[str, str]:
        return CIFAR_LICENCE, CIFAR_ORIGIN
