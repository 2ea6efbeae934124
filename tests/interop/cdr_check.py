#!/usr/bin/env python3
"""Checks gearbox_monitor's CDR bytes against rosbags, reading the same .msg files.

Usage: cdr_check.py MSG_DIR CASE_DIR

For every CASE_DIR/NAME.json ({"type": "pkg/msg/T", "value": {...}}) with its CASE_DIR/NAME.cdr
(written by the Rust test `msgs_cdr`), rosbags must deserialize the bytes to exactly the JSON
values, and rosbags' own serialization of those values must be byte-identical to ours. The
rosbags bytes go to CASE_DIR/NAME.rosbags.cdr for the Rust side to read back.
Standard types (std_msgs, diagnostic_msgs) come from rosbags' own ROS 2 Jazzy type store.
"""
import json
import pathlib
import sys

from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def as_plain(store, value):
    """rosbags message object -> plain JSON-like data (dict/list/scalars), constants left out."""
    if hasattr(value, "__msgtype__"):
        names = [name for name, _ in store.fielddefs[value.__msgtype__][1]]
        return {k: as_plain(store, getattr(value, k)) for k in names}
    if isinstance(value, (list, tuple)):
        return [as_plain(store, v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays
        return value.tolist()
    return value


def build(store, typename, data):
    """Plain data -> rosbags message object of `typename`."""
    fields = store.fielddefs[typename][1]
    kwargs = {}
    for name, (kind, spec) in fields:
        kwargs[name] = build_field(store, kind, spec, data[name])
    return store.types[typename](**kwargs)


NUMERIC = {
    "float64": "<f8", "float32": "<f4", "int8": "i1", "uint8": "u1", "int16": "<i2",
    "uint16": "<u2", "int32": "<i4", "uint32": "<u4", "int64": "<i8", "uint64": "<u8",
}


def build_field(store, kind, spec, value):
    from rosbags.typesys.base import Nodetype
    if kind == Nodetype.NAME:
        return build(store, spec, value)
    if kind in (Nodetype.SEQUENCE, Nodetype.ARRAY):
        sub_kind, sub_spec = spec[0]
        base = sub_spec[0] if sub_kind == Nodetype.BASE else None
        if base in NUMERIC:
            # rosbags holds sequences of numbers as numpy arrays.
            import numpy
            return numpy.array(value, dtype=NUMERIC[base])
        return [build_field(store, sub_kind, sub_spec, v) for v in value]
    return value


def same(a, b, path):
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: fields {sorted(a)} != {sorted(b)}"
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert float(a) == float(b), f"{path}: {a!r} != {b!r}"  # bit-exact, no NaN in cases
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def main():
    msg_dir, case_dir = map(pathlib.Path, sys.argv[1:3])
    store = get_typestore(Stores.ROS2_JAZZY)
    add = {}
    for f in sorted(msg_dir.glob("*.msg")):
        add.update(get_types_from_msg(f.read_text(), f"gearbox_monitor_msgs/msg/{f.stem}"))
    store.register(add)
    cases = sorted(case_dir.glob("*.json"))
    assert cases, f"no cases in {case_dir}"
    for case in cases:
        spec = json.loads(case.read_text())
        typename, expected = spec["type"], spec["value"]
        ours = case.with_suffix(".cdr").read_bytes()
        got = as_plain(store, store.deserialize_cdr(ours, typename))
        same(expected, got, case.stem)
        theirs = store.serialize_cdr(build(store, typename, expected), typename)
        assert bytes(theirs) == ours, (
            f"{case.stem}: rosbags bytes differ from ours\n ours   {ours.hex()}\n theirs {bytes(theirs).hex()}")
        case.with_suffix(".rosbags.cdr").write_bytes(bytes(theirs))
        print(f"ok {case.stem} ({typename}, {len(ours)} bytes)")
    print(f"{len(cases)} passed, 0 failed")


if __name__ == "__main__":
    main()
