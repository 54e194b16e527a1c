"""The typed results follow the current OpenAPI document: for every response the clients parse,
the test walks the response's schema (``$ref``, ``allOf``, nullable ``oneOf``, arrays) alongside
the model's dataclass fields, and every property the schema names must be a field of the model,
or be listed in :data:`KEPT_IN_EXTRA` with the reason it is left in ``extra``. A field the server
gains and the client forgets fails here; so does a field the client expects and the document lost.
The document is the committed one (``openapi/openapi.json``), which test_operations checks is the
one the server serves."""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Iterator, Mapping
from typing import Any

import pytest
from support import REPO

from graspd_client import (
    AnalyzeResult,
    GraspDatabase,
    GraspdStatusError,
    Health,
    RgbdDatabase,
    StereoDatabase,
)

DOC: dict[str, Any] = json.loads((REPO / "openapi" / "openapi.json").read_text())

#: (path, method, the model its JSON answer becomes): every JSON answer a client method parses.
PARSED = [
    ("/healthz", "get", Health),
    ("/readyz", "get", Health),
    ("/v1/analyze", "post", AnalyzeResult),
    ("/v1/plan", "post", GraspDatabase),
    ("/v1/plan/rgbd", "post", RgbdDatabase),
    ("/v1/plan/stereo", "post", StereoDatabase),
]

#: Properties deliberately not made fields: "Model.property" -> why (they stay in ``extra``).
KEPT_IN_EXTRA: dict[str, str] = {}


def resolve(schema: Mapping[str, Any]) -> dict[str, Any]:
    """The schema with ``$ref`` followed, ``allOf`` merged and a nullable ``oneOf`` unwrapped."""
    if "$ref" in schema:
        name = schema["$ref"].removeprefix("#/components/schemas/")
        return resolve(DOC["components"]["schemas"][name])
    if "allOf" in schema:
        merged: dict[str, Any] = {"type": "object", "properties": {}, "required": []}
        for part in schema["allOf"]:
            part = resolve(part)
            merged["properties"].update(part.get("properties", {}))
            merged["required"].extend(part.get("required", []))
        return merged
    if "oneOf" in schema:
        options = [o for o in schema["oneOf"] if o.get("type") != "null"]
        if len(options) == 1:
            return resolve(options[0])
    return dict(schema)


def model_of(annotation: Any) -> type[Any] | None:
    """The dataclass a field holds (itself, optional, or the items of a tuple/list), else None."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        found = [m for a in typing.get_args(annotation) if (m := model_of(a)) is not None]
        return found[0] if found else None
    if origin in (tuple, list):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        return model_of(args[0]) if len(args) == 1 else None
    if isinstance(annotation, type) and dataclasses.is_dataclass(annotation):
        return annotation
    return None


def walk(schema: Mapping[str, Any], model: type[Any], where: str) -> Iterator[tuple[str, str]]:
    """(where, problem) for every property of ``schema`` that ``model`` lacks, at every depth."""
    schema = resolve(schema)
    if schema.get("type") == "array":
        yield from walk(schema["items"], model, f"{where}[]")
        return
    hints = typing.get_type_hints(model)
    fields = {f.name for f in dataclasses.fields(model)}
    for name, sub in schema.get("properties", {}).items():
        if f"{model.__name__}.{name}" in KEPT_IN_EXTRA:
            continue
        if name not in fields:
            yield f"{where}.{name}", f"not a field of {model.__name__}"
            continue
        nested = model_of(hints[name])
        target = resolve(sub)
        if target.get("type") == "array":
            target = resolve(target["items"])
        if nested is not None and target.get("properties"):
            yield from walk(sub, nested, f"{where}.{name}")
        elif nested is not None:
            yield f"{where}.{name}", f"{model.__name__}.{name} is a {nested.__name__}, the schema no object"


def response_schema(path: str, method: str) -> Mapping[str, Any]:
    schema: Mapping[str, Any] = DOC["paths"][path][method]["responses"]["200"]["content"]["application/json"][
        "schema"
    ]
    return schema


@pytest.mark.parametrize(("path", "method", "model"), PARSED, ids=[f"{m} {p}" for p, m, _ in PARSED])
def test_every_property_of_the_answer_is_a_field_of_its_model(path: str, method: str, model: type) -> None:
    missing = list(walk(response_schema(path, method), model, model.__name__))
    assert not missing, "\n".join(f"{where}: {why}" for where, why in missing)


def test_every_property_kept_in_extra_still_exists_in_the_document() -> None:
    names = set()
    for schema in DOC["components"]["schemas"].values():
        resolved = resolve(schema)
        names.update(resolved.get("properties", {}))
    stale = [key for key in KEPT_IN_EXTRA if key.partition(".")[2] not in names]
    assert not stale, stale


def test_the_walk_sees_a_field_the_client_would_forget() -> None:
    """The check itself: a property added to a copy of the schema is reported, at its depth."""
    schema = resolve(response_schema("/v1/plan", "post"))
    schema["properties"] = {**schema["properties"], "gripper": {"type": "string"}}
    objects = resolve(schema["properties"]["objects"]["items"])
    objects["properties"] = {**objects["properties"], "mass_kg": {"type": "number"}}
    schema["properties"]["objects"] = {"type": "array", "items": objects}
    missing = sorted(where for where, _ in walk(schema, GraspDatabase, "GraspDatabase"))
    assert missing == ["GraspDatabase.gripper", "GraspDatabase.objects[].mass_kg"], missing


#: Problem members the errors do not repeat as attributes (they are in ``error.problem``).
PROBLEM_ONLY_IN_THE_DOCUMENT = {"type": "https://graspd.dev/problems/<code>: the code, as a URI"}


def test_every_member_of_the_problem_document_is_an_attribute_of_the_errors() -> None:
    error = GraspdStatusError(400, "code", "title", "detail", "id", None, {"code": "code"})
    members = resolve(DOC["components"]["schemas"]["Problem"])["properties"]
    missing = [m for m in members if m not in PROBLEM_ONLY_IN_THE_DOCUMENT and not hasattr(error, m)]
    assert not missing, missing
    assert set(PROBLEM_ONLY_IN_THE_DOCUMENT) <= set(members)
    # And every error response of every operation is that document.
    checked = 0
    for path, operations in DOC["paths"].items():
        for method, operation in operations.items():
            for status, response in operation.get("responses", {}).items():
                if status.startswith(("4", "5")):
                    schema = response["content"]["application/problem+json"]["schema"]
                    assert resolve(schema) == resolve(DOC["components"]["schemas"]["Problem"]), (path, method)
                    checked += 1
    assert checked >= 10, checked
