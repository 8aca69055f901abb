#!/usr/bin/env python3
"""Seed corpora and dictionaries for the libFuzzer targets of tests/fuzz.

From the example scenarios (scenarios/examples/*.yaml) it writes, under OUT:
  seeds/schema/     each example file whole
  seeds/quantity/   each distinct scalar value of the examples (the quantity text)
  seeds/set_path/   each leaf of the examples as a --set option "PATH=VALUE"
                    (PATH with .key and [index] steps, VALUE the scalar as written)
  TARGET.dict       the hand-written DICTS/TARGET.dict of each target, and for
                    set_path and schema every key of the examples after it
Usage: fuzz_seeds.py OUT DICTS EXAMPLE.yaml...
"""
import hashlib
import os
import sys

import yaml


def leaves(node, path):
    """(path, scalar text) for every scalar under node."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, node


def keys(node, out):
    if isinstance(node, dict):
        for k, v in node.items():
            out.add(str(k))
            keys(v, out)
    elif isinstance(node, list):
        for v in node:
            keys(v, out)


def text_of(value):
    if value is True:
        return "true"
    if value is False:
        return "false"
    if value is None:
        return "null"
    return str(value)


def write_seed(folder, data):
    os.makedirs(folder, exist_ok=True)
    name = hashlib.sha1(data).hexdigest()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def main():
    out, dicts, examples = sys.argv[1], sys.argv[2], sys.argv[3:]
    # BaseLoader keeps every scalar as the text written ("500 nm", "0.785", "true").
    all_keys = set()
    for path in examples:
        with open(path, "rb") as f:
            raw = f.read()
        write_seed(os.path.join(out, "seeds", "schema"), raw)
        doc = yaml.load(raw.decode("utf-8"), Loader=yaml.BaseLoader)
        keys(doc, all_keys)
        for p, v in leaves(doc, ""):
            text = text_of(v)
            write_seed(os.path.join(out, "seeds", "quantity"), text.encode("utf-8"))
            write_seed(os.path.join(out, "seeds", "set_path"), f"{p}={text}".encode("utf-8"))
    for target in ("quantity", "set_path", "schema"):
        with open(os.path.join(dicts, target + ".dict"), encoding="utf-8") as f:
            text = f.read()
        if target != "quantity":
            text += "# the keys of the examples\n"
            for k in sorted(all_keys):
                text += '"%s"\n' % k.replace("\\", "\\\\").replace('"', '\\"')
        with open(os.path.join(out, target + ".dict"), "w", encoding="utf-8") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
