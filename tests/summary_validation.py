"""Validation of --summary files (format/summary.md) against
format/summary.schema.json, with a small validator of the JSON Schema
keywords the schema uses (type, enum, const, pattern, required, properties,
additionalProperties, items, minItems, minProperties, minimum, maximum,
exclusiveMinimum, allOf, oneOf, if/then, $ref), since Debian's
python3-jsonschema is not always installed. When it is, the same document is
also checked with it, so the schema stays real JSON Schema."""
import json
import os
import re

SCHEMA_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "format", "summary.schema.json")

TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
}


def load_schema():
    with open(SCHEMA_PATH) as f:
        return json.load(f)


def errors_of(value, schema, root, path="$"):
    """Every way `value` breaks `schema`, as "path: what" lines."""
    if "$ref" in schema:
        target = root
        for part in schema["$ref"].lstrip("#/").split("/"):
            target = target[part]
        return errors_of(value, target, root, path)
    errors = []
    if "type" in schema:
        allowed = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(TYPES[t](value) for t in allowed):
            return [f"{path}: expected {' or '.join(allowed)}, got {json.dumps(value)[:60]}"]
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{path}: {json.dumps(value)[:60]} is not one of {schema['enum']}")
    if "const" in schema and value != schema["const"]:
        errors.append(f"{path}: expected {schema['const']!r}")
    if isinstance(value, str) and "pattern" in schema and not re.search(schema["pattern"], value):
        errors.append(f"{path}: {value!r} does not match {schema['pattern']}")
    if TYPES["number"](value):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{path}: {value} is below {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{path}: {value} is above {schema['maximum']}")
        if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:
            errors.append(f"{path}: {value} is not above {schema['exclusiveMinimum']}")
    if isinstance(value, dict):
        for key in schema.get("required", []):
            if key not in value:
                errors.append(f"{path}: required key {key!r} is missing")
        if len(value) < schema.get("minProperties", 0):
            errors.append(f"{path}: fewer than {schema['minProperties']} keys")
        properties = schema.get("properties", {})
        for key, item in value.items():
            if key in properties:
                errors += errors_of(item, properties[key], root, f"{path}.{key}")
            elif isinstance(schema.get("additionalProperties"), dict):
                errors += errors_of(item, schema["additionalProperties"], root, f"{path}.{key}")
            elif schema.get("additionalProperties") is False:
                errors.append(f"{path}: unexpected key {key!r}")
    if isinstance(value, list):
        if len(value) < schema.get("minItems", 0):
            errors.append(f"{path}: fewer than {schema['minItems']} items")
        if "items" in schema:
            for i, item in enumerate(value):
                errors += errors_of(item, schema["items"], root, f"{path}[{i}]")
    for part in schema.get("allOf", []):
        errors += errors_of(value, part, root, path)
    if "oneOf" in schema:
        passing = [part for part in schema["oneOf"] if not errors_of(value, part, root, path)]
        if len(passing) != 1:
            errors.append(f"{path}: matches {len(passing)} of the {len(schema['oneOf'])} forms, not exactly one")
    if "if" in schema and not errors_of(value, schema["if"], root, path):
        errors += errors_of(value, schema.get("then", {}), root, path)
    return errors


def validate(document, schema):
    """The list of errors (empty when valid), from this validator and, when installed, python3-jsonschema."""
    errors = errors_of(document, schema, schema)
    try:
        import jsonschema
    except ImportError:
        return errors
    for e in jsonschema.Draft7Validator(schema).iter_errors(document):
        errors.append("jsonschema: " + "/".join(str(p) for p in e.absolute_path) + ": " + e.message[:200])
    return errors
