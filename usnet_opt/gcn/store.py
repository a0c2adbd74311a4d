"""A store of meta parameters: safetensors files plus a JSON manifest (no pickles).

Layout of a store directory::

    manifest.json          format, version, width, layers, bias, output, preset, seed, mode,
                           buckets, settings, training (meta-training options such as the
                           guard), provenance (command, wall_time_s, torch_version: see
                           MetaStore.annotate), and per entry: file, sha256, n range,
                           episodes, shapes
    n002.safetensors ...   one file per entry ("per-n": one per n; "shared": one; "buckets": one
                           per n-range)
    curves/                meta-training loss curves (JSON per entry, curves.csv)

:meth:`MetaStore.load` refuses (``DataFileError``) a manifest of another format or version, a
store whose network settings differ from the caller's, a tensor file whose sha256 differs from
the manifest's (tampering or corruption), and tensors whose names or shapes do not fit.

Coverage. A store serves the n it was trained for: "per-n" the stored n, "buckets" the stored
buckets, "shared" the n range recorded with its entry (``n_range``; the network's parameters do
not depend on n, but an initialisation has only been learnt for that range).
:meth:`MetaStore.coverage` lists those ranges; a caller that finds no entry for its n must say so
(:class:`MetaStoreCoverageWarning`), not start from random parameters silently.

The shipped store. ``usnet_opt/gcn/data/meta/`` holds one store trained by the command recorded
in its manifest (``"command"``); :func:`shipped_store_path` finds it inside the installed
package (``pip install -e .`` or a wheel; nothing outside the package is read), and
``CRMGC(meta_store="shipped")`` uses it.
"""

from __future__ import annotations

import hashlib
import json
import os
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Mapping

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from usnet_opt.errors import DataFileError, InvalidParameterError, parameter_message
from usnet_opt.gcn.presets import GCNSettings

__all__ = [
    "STORE_FORMAT",
    "STORE_VERSION",
    "SHIPPED",
    "MetaStore",
    "MetaStoreCoverageWarning",
    "expected_shapes",
    "shipped_store_path",
]

STORE_FORMAT = "usnet-opt-gcn-meta"
STORE_VERSION = 1
MANIFEST = "manifest.json"
Mode = Literal["per-n", "shared", "buckets"]
#: Settings that change the parameters' shapes or meaning; a store must match them.
_NETWORK_KEYS = ("width", "layers", "bias", "output")
#: The name that selects the store shipped inside the package (``CRMGC(meta_store="shipped")``).
SHIPPED = "shipped"
#: Where the shipped store lies, relative to the ``usnet_opt.gcn`` package.
_SHIPPED_PARTS = ("data", "meta")


class MetaStoreCoverageWarning(UserWarning):
    """A meta-parameter store has no entry for the swarm's n: the GCN starts from random parameters."""


def shipped_store_path() -> Path:
    """Directory of the meta-parameter store shipped as package data.

    Raises
    ------
    DataFileError
        When the installed package lacks it (a build that dropped the package data).
    """
    root = resources.files("usnet_opt.gcn")
    for part in _SHIPPED_PARTS:
        root = root / part
    path = Path(str(root))
    if not (path / MANIFEST).is_file():
        raise DataFileError(
            f"The shipped meta-parameter store is missing from the installed package ({path / MANIFEST} not found); "
            "reinstall usnet-opt with its package data."
        )
    return path


def expected_shapes(*, width: int, layers: int, bias: bool) -> dict[str, list[int]]:
    """Names and shapes of the GCN's parameters (without building it)."""
    sizes = [3] + [int(width)] * (int(layers) - 1) + [3]
    shapes: dict[str, list[int]] = {}
    for q, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        shapes[f"layers.{q}.weight"] = [a, b]
        if bias:
            shapes[f"layers.{q}.bias"] = [1, b]
    return shapes


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _write_json_atomic(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
    os.replace(tmp, path)


class MetaStore:
    """Meta parameters Gamma*_n of the CR-MGC network, per n, shared, or per n-bucket.

    Use :meth:`create` to start (or resume) a store and :meth:`open` to read one.

    Examples
    --------
    >>> import tempfile
    >>> from usnet_opt.gcn.presets import gcn_settings
    >>> from usnet_opt.gcn.model import build_model
    >>> s = gcn_settings(width=4, layers=2)
    >>> store = MetaStore.create(tempfile.mkdtemp(), settings=s, seed=0)
    >>> store.save(5, build_model(s).state_dict())
    'n005'
    >>> sorted(store.load(5, settings=s))
    ['layers.0.bias', 'layers.0.weight', 'layers.1.bias', 'layers.1.weight']
    """

    def __init__(self, directory: str | Path, manifest: dict[str, Any]) -> None:
        self.directory = Path(directory)
        self.manifest = manifest

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def create(
        cls,
        directory: str | Path,
        *,
        settings: GCNSettings,
        seed: int,
        mode: Mode = "per-n",
        buckets: list[tuple[int, int]] | None = None,
        training: Mapping[str, Any] | None = None,
    ) -> "MetaStore":
        """Create a store, or reopen an existing one made with the same settings (resume).

        Parameters
        ----------
        training : mapping, optional
            Meta-training options beyond ``settings`` (e.g. the guard and selection of
            :func:`usnet_opt.gcn.meta.meta_train`), recorded as ``"training"``; a resumed store
            must have been made with the same ones.

        Raises
        ------
        DataFileError
            When ``directory`` holds a store made with other settings, seed, mode or training
            options.
        """
        if mode not in ("per-n", "shared", "buckets"):
            raise InvalidParameterError(parameter_message("mode", "MetaStore.create", "'per-n', 'shared' or 'buckets'", mode))
        if mode == "buckets" and not buckets:
            raise InvalidParameterError(
                parameter_message("buckets", "MetaStore.create", "a list of (n_low, n_high) for mode 'buckets'", buckets)
            )
        directory = Path(directory)
        wanted = {
            "format": STORE_FORMAT,
            "version": STORE_VERSION,
            **{key: getattr(settings, key) for key in _NETWORK_KEYS},
            "preset": settings.name,
            "seed": int(seed),
            "mode": mode,
            "buckets": [list(map(int, b)) for b in (buckets or [])],
            "settings": settings.to_dict(),
            "training": json.loads(json.dumps(dict(training or {}))),
            "entries": {},
        }
        if (directory / MANIFEST).exists():
            store = cls.open(directory)
            for key in (*_NETWORK_KEYS, "preset", "seed", "mode", "buckets", "training"):
                # Stores written before "training" was recorded were made without extra options.
                if store.manifest.get(key, {} if key == "training" else None) != wanted[key]:
                    raise DataFileError(
                        f"The store {directory} was made with {key}={store.manifest.get(key)!r}; "
                        f"this run asks for {key}={wanted[key]!r}. Use another directory."
                    )
            return store
        directory.mkdir(parents=True, exist_ok=True)
        _write_json_atomic(directory / MANIFEST, wanted)
        return cls(directory, wanted)

    @classmethod
    def open(cls, directory: str | Path) -> "MetaStore":
        """Open an existing store.

        Raises
        ------
        DataFileError
            When the manifest is missing, not JSON, or of another format or version.
        """
        path = Path(directory) / MANIFEST
        try:
            manifest = json.loads(path.read_text())
        except FileNotFoundError:
            raise DataFileError(f"No meta-parameter store at {directory}: {MANIFEST} is missing.") from None
        except (OSError, json.JSONDecodeError) as exc:
            raise DataFileError(f"The manifest {path} is unreadable or not JSON: {exc}") from exc
        if not isinstance(manifest, dict) or manifest.get("format") != STORE_FORMAT:
            raise DataFileError(f"The manifest {path} is not a {STORE_FORMAT} manifest.")
        if manifest.get("version") != STORE_VERSION:
            raise DataFileError(
                f"The manifest {path} has version {manifest.get('version')!r}; this usnet-opt reads version {STORE_VERSION}."
            )
        for key in (*_NETWORK_KEYS, "mode", "entries"):
            if key not in manifest:
                raise DataFileError(f"The manifest {path} lacks the field {key!r}.")
        return cls(directory, manifest)

    # -- keys ------------------------------------------------------------------------------------
    def key_for(self, n: int) -> str | None:
        """Entry that serves n remaining UAVs (None when the store has no slot for n)."""
        mode = self.manifest["mode"]
        if mode == "per-n":
            return f"n{int(n):03d}"
        if mode == "shared":
            return "shared"
        for low, high in self.manifest.get("buckets", []):
            if low <= n <= high:
                return f"b{low:03d}-{high:03d}"
        return None

    def has(self, n: int) -> bool:
        """Whether the store covers n: an entry for it exists (and, for "shared", n is in its range)."""
        key = self.key_for(n)
        if key is None or key not in self.manifest["entries"]:
            return False
        n_range = self.manifest["entries"][key].get("n_range")
        return n_range is None or int(n_range[0]) <= int(n) <= int(n_range[1])

    def coverage(self) -> list[list[int]]:
        """The n ranges ``[low, high]`` the stored entries serve, merged and sorted."""
        spans = []
        for key, entry in self.manifest["entries"].items():
            if entry.get("n_range") is not None:
                spans.append([int(entry["n_range"][0]), int(entry["n_range"][1])])
            elif key.startswith("n") and key[1:].isdigit():
                spans.append([int(key[1:]), int(key[1:])])
        spans.sort()
        merged: list[list[int]] = []
        for low, high in spans:
            if merged and low <= merged[-1][1] + 1:
                merged[-1][1] = max(merged[-1][1], high)
            else:
                merged.append([low, high])
        return merged

    def describe_coverage(self) -> str:
        """Human-readable :meth:`coverage`, e.g. ``"n = 2..200"`` or ``"no n (the store is empty)"``."""
        spans = self.coverage()
        if not spans:
            return "no n (the store is empty)"
        return "n = " + ", ".join(f"{a}" if a == b else f"{a}..{b}" for a, b in spans)

    def has_key(self, key: str) -> bool:
        return key in self.manifest["entries"]

    @property
    def size_bytes(self) -> int:
        """Bytes of all tensor files."""
        return sum((self.directory / e["file"]).stat().st_size for e in self.manifest["entries"].values())

    def check_settings(self, settings: GCNSettings) -> None:
        """Raise DataFileError when the store's network settings differ from ``settings``."""
        for key in _NETWORK_KEYS:
            if self.manifest.get(key) != getattr(settings, key):
                raise DataFileError(
                    f"The meta-parameter store {self.directory} holds networks with {key}={self.manifest.get(key)!r}; "
                    f"the GCN asks for {key}={getattr(settings, key)!r}."
                )

    def annotate(self, **fields: Any) -> None:
        """Record JSON-ready provenance (e.g. the training command and its wall time) in the manifest.

        Raises
        ------
        InvalidParameterError
            For a field that would overwrite one the store itself keeps.
        """
        reserved = {"format", "version", *_NETWORK_KEYS, "preset", "seed", "mode", "buckets", "settings",
                    "training", "entries"}
        clash = sorted(set(fields) & reserved)
        if clash:
            raise InvalidParameterError(
                parameter_message("field", "MetaStore.annotate", f"not one of {sorted(reserved)}", clash[0])
            )
        self.manifest.update(json.loads(json.dumps(fields)))
        _write_json_atomic(self.directory / MANIFEST, self.manifest)

    # -- tensors ---------------------------------------------------------------------------------
    def save(self, n: int, state: Mapping[str, torch.Tensor], *, key: str | None = None, **extra: Any) -> str:
        """Store ``state`` for n (or under ``key``), record its sha256; returns the key."""
        key = key or self.key_for(n)
        if key is None:
            raise InvalidParameterError(parameter_message("n", "MetaStore.save", "inside one of the store's buckets", n))
        tensors = {name: t.detach().cpu().contiguous() for name, t in state.items()}
        filename = f"{key}.safetensors"
        tmp = self.directory / (filename + ".tmp")
        # One metadata entry only: safetensors writes its metadata map in hash order, so two
        # entries made the bytes (and the sha256) of identical tensors differ from run to run.
        save_file(tensors, str(tmp), metadata={"format": STORE_FORMAT})
        os.replace(tmp, self.directory / filename)
        # safetensors writes 0600; a store is data to share (package data, other users' runs).
        os.chmod(self.directory / filename, 0o644)
        self.manifest["entries"][key] = {
            "file": filename,
            "sha256": _sha256(self.directory / filename),
            "shapes": {name: list(t.shape) for name, t in tensors.items()},
            **extra,
        }
        _write_json_atomic(self.directory / MANIFEST, self.manifest)
        return key

    def load(self, n: int, *, settings: GCNSettings | None = None, key: str | None = None) -> dict[str, torch.Tensor] | None:
        """Parameters for n (None when the store does not cover n, see :meth:`has`).

        Raises
        ------
        DataFileError
            Settings mismatch, missing file, sha256 mismatch (tampering), unreadable file, or
            tensor names / shapes that do not fit the network.
        """
        if settings is not None:
            self.check_settings(settings)
        if key is None:
            if not self.has(n):
                return None
            key = self.key_for(n)
        if key is None or key not in self.manifest["entries"]:
            return None
        entry = self.manifest["entries"][key]
        path = self.directory / entry["file"]
        if not path.exists():
            raise DataFileError(f"The meta-parameter file {path} listed in the manifest is missing.")
        digest = _sha256(path)
        if digest != entry.get("sha256"):
            raise DataFileError(
                f"The meta-parameter file {path} has sha256 {digest}, the manifest records {entry.get('sha256')}: "
                "the file was modified or corrupted."
            )
        try:
            tensors = load_file(str(path))
        except (SafetensorError, OSError, ValueError) as exc:
            raise DataFileError(f"The meta-parameter file {path} is not a readable safetensors file: {exc}") from exc
        reference = {k: self.manifest[k] for k in _NETWORK_KEYS}
        shapes = expected_shapes(width=reference["width"], layers=reference["layers"], bias=reference["bias"])
        got = {name: list(t.shape) for name, t in tensors.items()}
        if got != shapes:
            raise DataFileError(
                f"The meta-parameter file {path} holds tensors {got}; a GCN with width {reference['width']} and "
                f"{reference['layers']} layers needs {shapes}."
            )
        return tensors
