"""Case files (TOML): the contract between users, other tools and designcalc.

A case file starts with a ``[case]`` table (``id``, ``title``, ``model``, ``source``, optional
``notes``); ``model`` selects the schema of the remaining tables. Values with units are strings in
pint syntax or bare numbers in SI (see :mod:`designcalc.files.units`). Unknown keys are errors. The
format is documented in ``docs/case-format.md``.

:func:`load_case` reads and validates a file and returns a :class:`Case`; every error is an
:class:`designcalc.errors.InputError` naming the field (``damper.elastic[3][0]``), the value and
what is allowed. The case file is only read, never written.

Model kinds register themselves with :func:`register_model`: a pydantic schema for the whole
document (tables are :class:`designcalc.files.cases.common.Table`, which forbids unknown keys) and a
``build(validated) -> model object`` function that may raise ``InputError``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import pydantic

from ...errors import InputError
from .common import CASE_DIRECTORY, CaseInfo, lookup, parse_loc, validation_to_input_error  # noqa: F401

#: model name -> (document schema, build function)
MODEL_LOADERS: dict[str, tuple[type[pydantic.BaseModel], Callable[[Any], Any]]] = {}
#: models whose case may carry a top-level ``[measurement]`` table (the acquisition chain of the
#: rig's records, :mod:`designcalc.files.acquisition`); it is parsed apart from the model's schema
#: and only ``designcalc diagnose`` and the report's diagnosis use it
MEASUREMENT_MODELS = ("sdof-step", "chain")


def register_model(name: str, schema: type[pydantic.BaseModel]):
    """Decorator: ``build(validated_document) -> model`` for ``[case] model = name``."""

    def deco(build):
        MODEL_LOADERS[name] = (schema, build)
        return build

    return deco


@dataclass(frozen=True)
class Case:
    """A validated case: metadata, the model object, the validated and raw documents, the hash;
    ``measurement`` the parsed ``[measurement]`` table
    (:class:`designcalc.signals.acquisition.Acquisition`, the defaults of every measured record),
    or None when the case has none."""

    info: CaseInfo
    model: Any
    validated: Any
    document: dict
    path: Path | None
    sha256: str
    measurement: Any = None

    @property
    def id(self) -> str:
        return self.info.id


def parse_case(text: str, source: str = "<string>", base_dir: Path | None = None) -> Case:
    """Validate case-file text (TOML) and build its model; see :func:`load_case`. Files the case
    names are relative to ``base_dir`` (default: the working directory)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("(file)", source, f"is not valid TOML: {exc}", source) from None
    except RecursionError:
        raise InputError("(file)", source, "is not a case file: values are nested too deeply", source) from None
    return case_from_document(doc, source, sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
                              base_dir=base_dir)


def case_from_document(doc: dict, source: str = "<document>", path: Path | None = None,
                       sha256: str | None = None, base_dir: Path | None = None) -> Case:
    """Validate a TOML document (a dict, e.g. a case edited by a sweep) and build its model.

    Same rules and errors as a case file. ``sha256`` defaults to the hash of the document's
    canonical JSON (when there is no file text to hash). Files the case names (a measured flywheel
    speed record) are relative to ``base_dir``, else to the directory of ``path``, else to the
    working directory.
    """
    _load_registry()
    if "case" not in doc or not isinstance(doc["case"], dict):
        raise InputError("case", None, "a [case] table with id, title, model and source is required", source)
    model_name = doc["case"].get("model")
    if model_name not in MODEL_LOADERS:
        raise InputError("case.model", model_name, f"must be one of {sorted(MODEL_LOADERS)}", source)
    schema, build = MODEL_LOADERS[model_name]
    measurement = None
    if model_name in MEASUREMENT_MODELS and "measurement" in doc:
        from ..acquisition import case_acquisition

        measurement = case_acquisition(doc["measurement"], source)  # refused naming the file
        doc_checked = {k: v for k, v in doc.items() if k != "measurement"}
    else:
        doc_checked = doc
    base = base_dir if base_dir is not None else (Path(path).parent if path is not None else None)
    token = CASE_DIRECTORY.set(Path(base) if base is not None else None)
    try:
        validated = schema.model_validate(doc_checked)
        model = build(validated)
    except RecursionError:
        raise InputError("(file)", source, "is not a case file: values are nested too deeply", source) from None
    except pydantic.ValidationError as exc:
        err = validation_to_input_error(exc, doc, model_name, schema)
        if model_name in MEASUREMENT_MODELS and "allowed keys here: " in err.allowed and not set(".[") & set(err.field):
            err = InputError(err.field, err.value, err.allowed + ", measurement")  # a top-level key
        raise err.with_source(source) from None
    except InputError as exc:
        raw = lookup(doc, parse_loc(exc.field))
        if raw is not None and not isinstance(raw, (dict, list)):
            exc = InputError(exc.field, raw, exc.allowed)
        raise exc.with_source(source) from None
    finally:
        CASE_DIRECTORY.reset(token)
    if sha256 is None:
        try:
            sha256 = hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()
        except RecursionError:
            raise InputError("(file)", source, "is not a case file: values are nested too deeply", source) from None
    return Case(info=validated.case, model=model, validated=validated, document=doc, path=path,
                sha256=sha256, measurement=measurement)


def load_case(path: str | Path) -> Case:
    """Read and validate a case file.

    Parameters
    ----------
    path : path
        The TOML case file.

    Returns
    -------
    Case
        With ``sha256`` the hash of the file's bytes.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError("CASE", str(path), f"cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is not part of the text
    except UnicodeDecodeError:
        raise InputError("CASE", str(path), "must be UTF-8 text") from None
    case = parse_case(text, str(path), base_dir=path.parent)
    return dataclasses.replace(case, path=path, sha256=hashlib.sha256(raw).hexdigest())


def _load_registry() -> None:
    """Import the modules that register model kinds (kept lazy to avoid import cycles)."""
    from . import sdof  # noqa: F401
    from . import rig  # noqa: F401
    from . import chain  # noqa: F401
    from . import runup  # noqa: F401
