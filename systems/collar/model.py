"""The trained collar detector, and its model file.

A :class:`CollarModel` holds what Ramisa et al.'s three layers need at detection time: the
parameters, the visual vocabularies (§II-A), the window shapes (§II-B), the logistic
regression's w and b (eq. 1) and the χ² SVM's support vectors, dual coefficients, intercept
and γ (eq. 4).

The file is one ``.npz`` archive, read with ``allow_pickle=False``: the arrays, plus a
``meta`` entry holding JSON (format name and version, the parameters, the scalars, training
information, and a SHA-256 of every array). Loading checks the format and version, that every
expected array is there with the right shape, and the checksums, and names what is wrong.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import typing
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from systems.collar.classifiers import Chi2Svm, LogisticModel
from systems.collar.features import feature_kinds
from systems.collar.params import (
    SIFT_DIM,
    CollarParams,
    DetectionParams,
    FeatureParams,
    TrainingParams,
)

FORMAT = "laundry_station.collar_model"
VERSION = 1


class CollarModelError(ValueError):
    """A model file that cannot be used: missing, corrupted, another format or version, or
    inconsistent arrays. The message names the file and what is wrong."""


@dataclass(frozen=True, eq=False)
class CollarModel:
    """A trained detector (see the module docstring). ``vocabularies`` maps "sift" / "gdh"
    to (K, D) word centres, in the feature set's order; ``info`` is free JSON-able training
    information (sample counts, timings)."""

    params: CollarParams
    vocabularies: dict[str, NDArray[np.float32]]
    window_shapes: NDArray[np.int64]
    logistic: LogisticModel
    svm: Chi2Svm
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def feature_set(self) -> str:
        return self.params.training.feature_set

    @property
    def kinds(self) -> tuple[str, ...]:
        return feature_kinds(self.feature_set)

    @property
    def dim(self) -> int:
        """Length of a BoF vector: the vocabulary sizes summed."""
        return sum(self.vocabularies[k].shape[0] for k in self.kinds)

    def __post_init__(self) -> None:
        check_model(self, "model")


def _descriptor_dim(kind: str, params: CollarParams) -> int:
    return SIFT_DIM if kind == "sift" else params.features.gdh_dim


def check_model(model: CollarModel, where: str) -> None:
    """Shapes of the model's arrays against each other and its parameters.

    Raises:
        CollarModelError: the first inconsistency, prefixed with ``where``.
    """
    kinds = feature_kinds(model.params.training.feature_set)
    if set(model.vocabularies) != set(kinds):
        raise CollarModelError(f"{where}: vocabularies {sorted(model.vocabularies)} do not "
                               f"match the feature set {model.params.training.feature_set!r}")
    for kind in kinds:
        v = model.vocabularies[kind]
        if v.ndim != 2 or v.shape[1] != _descriptor_dim(kind, model.params) or v.shape[0] < 1:
            raise CollarModelError(f"{where}: vocabulary_{kind} has shape {v.shape}, expected "
                                   f"(K, {_descriptor_dim(kind, model.params)})")
    dim = sum(model.vocabularies[k].shape[0] for k in kinds)
    ws = model.window_shapes
    if ws.ndim != 2 or ws.shape[1] != 2 or len(ws) == 0 or (ws < 1).any():
        raise CollarModelError(f"{where}: window_shapes has shape {ws.shape}, expected (S, 2) "
                               "positive sizes")
    if model.logistic.coef.shape != (dim,):
        raise CollarModelError(f"{where}: logistic_coef has shape {model.logistic.coef.shape}, "
                               f"expected ({dim},)")
    sv, dc = model.svm.support_vectors, model.svm.dual_coef
    if sv.ndim != 2 or sv.shape[1] != dim or dc.shape != (sv.shape[0],) or len(dc) == 0:
        raise CollarModelError(f"{where}: svm_support_vectors {sv.shape} / svm_dual_coef "
                               f"{dc.shape} do not fit BoF vectors of length {dim}")
    scalars = (model.logistic.intercept, model.svm.intercept, model.svm.gamma)
    arrays = [*model.vocabularies.values(), model.logistic.coef, sv, dc]
    if not all(np.isfinite(s) for s in scalars) or not all(np.isfinite(a).all() for a in arrays):
        raise CollarModelError(f"{where}: non-finite values in the learned arrays")
    if not model.svm.gamma > 0:
        raise CollarModelError(f"{where}: svm gamma must be positive, got {model.svm.gamma}")


# --- JSON of the parameter dataclasses -------------------------------------------------


def _to_jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [_to_jsonable(v) for v in obj]
    return obj


def _from_jsonable(cls: type, data: Any, where: str) -> Any:
    """Rebuilds a parameter dataclass; unknown or missing keys are errors naming them."""
    if not isinstance(data, dict):
        raise CollarModelError(f"{where} must be a JSON object")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    missing = sorted(names - set(data))
    if unknown or missing:
        raise CollarModelError(f"{where}: unknown keys {unknown}, missing keys {missing}")
    kwargs = {}
    for name in names:
        value, hint = data[name], hints[name]
        if dataclasses.is_dataclass(hint):
            value = _from_jsonable(hint, value, f"{where}.{name}")
        elif typing.get_origin(hint) is tuple and isinstance(value, list):
            value = tuple(value)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as err:
        raise CollarModelError(f"{where}: {err}") from err


_NESTED = {"features": FeatureParams, "training": TrainingParams, "detection": DetectionParams}


def _params_from_json(data: Any, where: str) -> CollarParams:
    if not isinstance(data, dict) or set(data) != set(_NESTED):
        raise CollarModelError(f"{where}: params must hold exactly {sorted(_NESTED)}")
    return CollarParams(**{k: _from_jsonable(cls, data[k], f"{where}.{k}")
                           for k, cls in _NESTED.items()})


# --- the file ------------------------------------------------------------------------


def _sha256(a: NDArray) -> str:
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}{a.shape}".encode())
    h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _arrays(model: CollarModel) -> dict[str, NDArray]:
    arrays: dict[str, NDArray] = {
        f"vocabulary_{k}": np.asarray(model.vocabularies[k], np.float32) for k in model.kinds
    }
    arrays["window_shapes"] = np.asarray(model.window_shapes, np.int64)
    arrays["logistic_coef"] = np.asarray(model.logistic.coef, np.float64)
    arrays["svm_support_vectors"] = np.asarray(model.svm.support_vectors, np.float64)
    arrays["svm_dual_coef"] = np.asarray(model.svm.dual_coef, np.float64)
    return arrays


def expected_arrays(feature_set: str) -> tuple[str, ...]:
    """Names of the arrays a model file of this feature set holds (besides ``meta``)."""
    return (*(f"vocabulary_{k}" for k in feature_kinds(feature_set)), "window_shapes",
            "logistic_coef", "svm_support_vectors", "svm_dual_coef")


def save_model(path: str | Path, model: CollarModel) -> Path:
    """Writes ``model`` to ``path`` (".npz" appended when missing, as numpy does); returns
    the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    arrays = _arrays(model)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "params": _to_jsonable(model.params),
        "logistic": {"intercept": model.logistic.intercept, "C": model.logistic.C},
        "svm": {"intercept": model.svm.intercept, "gamma": model.svm.gamma, "C": model.svm.C},
        "info": model.info,
        "sha256": {name: _sha256(a) for name, a in arrays.items()},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)
    return path


def _read_meta(path: Path, store: Any) -> dict[str, Any]:
    if "meta" not in store.files:
        raise CollarModelError(f"{path}: not a collar model (no 'meta' entry)")
    try:
        meta = json.loads(str(store["meta"][()]))
    except (ValueError, TypeError) as err:
        raise CollarModelError(f"{path}: 'meta' is not valid JSON ({err})") from err
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else None
        raise CollarModelError(f"{path}: not a collar model (format {got!r}, expected "
                               f"{FORMAT!r})")
    if meta.get("version") != VERSION:
        raise CollarModelError(f"{path}: model file version {meta.get('version')!r}; this "
                               f"code reads version {VERSION} — retrain the model")
    for key in ("params", "logistic", "svm", "sha256", "info"):
        if key not in meta:
            raise CollarModelError(f"{path}: 'meta' has no key {key!r}")
    return meta


def _scalar(section: dict, key: str, where: str) -> float:
    if not isinstance(section, dict) or key not in section:
        raise CollarModelError(f"{where} has no key {key!r}")
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CollarModelError(f"{where}.{key} must be a number, got {value!r}")
    return float(value)


def load_model(path: str | Path) -> CollarModel:
    """Reads a model written by :func:`save_model`.

    Raises:
        CollarModelError: no such file, not a zip/npz, another format or version, a missing
            array or key (named), a checksum mismatch, inconsistent shapes.
    """
    path = Path(path)
    if not path.is_file():
        raise CollarModelError(f"{path}: no such model file")
    try:
        with np.load(path, allow_pickle=False) as store:
            meta = _read_meta(path, store)
            params = _params_from_json(meta["params"], f"{path}: meta.params")
            names = expected_arrays(params.training.feature_set)
            missing = [n for n in names if n not in store.files]
            if missing:
                raise CollarModelError(f"{path}: missing array(s) {missing}")
            arrays = {n: store[n] for n in names}
    except CollarModelError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
        raise CollarModelError(f"{path}: unreadable or corrupted model file ({err})") from err
    sums = meta["sha256"]
    for name, a in arrays.items():
        if not isinstance(sums, dict) or name not in sums:
            raise CollarModelError(f"{path}: meta.sha256 has no checksum for {name!r}")
        if _sha256(a) != sums[name]:
            raise CollarModelError(f"{path}: array {name!r} does not match its checksum "
                                   "(corrupted file)")
    logistic = LogisticModel(arrays["logistic_coef"].astype(np.float64),
                             _scalar(meta["logistic"], "intercept", f"{path}: meta.logistic"),
                             _scalar(meta["logistic"], "C", f"{path}: meta.logistic"))
    svm = Chi2Svm(arrays["svm_support_vectors"].astype(np.float64),
                  arrays["svm_dual_coef"].astype(np.float64),
                  _scalar(meta["svm"], "intercept", f"{path}: meta.svm"),
                  _scalar(meta["svm"], "gamma", f"{path}: meta.svm"),
                  _scalar(meta["svm"], "C", f"{path}: meta.svm"))
    vocab = {k: arrays[f"vocabulary_{k}"].astype(np.float32)
             for k in feature_kinds(params.training.feature_set)}
    try:
        return CollarModel(params, vocab, arrays["window_shapes"].astype(np.int64), logistic,
                           svm, meta["info"] if isinstance(meta["info"], dict) else {})
    except CollarModelError as err:
        raise CollarModelError(f"{path}: {err}") from err
