"""Compare two rosbag2 bags message by message: ``python scripts/compare_bags.py BAG_A BAG_B [--tol 1e-9]``.

For checking that a change of the code leaves ``bringup``'s output as it was: both bags must hold
the same topics with the same number of messages, and each pair of messages (in order) the same
fields, every float within ``--tol`` (absolute, or relative to its size when larger than 1; the
numbers that diagnostics carry as text too), every other value equal. Diagnostic values measured on the wall clock (keys ending in
``(wall clock)``) are skipped. Prints one line per topic and exits 1 on any difference.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def messages(bag: Path) -> dict[str, list]:
    """{topic: [deserialised message, ...]} in bag order."""
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        out = {c.topic: [] for c in reader.connections}
        for connection, _, raw in reader.messages():
            out[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    return out


def differences(a, b, path: str, tol: float):
    """Yield (path, a, b) for every leaf that differs."""
    if isinstance(a, float) or isinstance(b, float):
        if not (math.isclose(a, b, rel_tol=tol, abs_tol=tol) or (math.isnan(a) and math.isnan(b))):
            yield path, a, b
    elif isinstance(a, np.ndarray):
        if a.shape != b.shape or not np.allclose(a, b, rtol=tol, atol=tol, equal_nan=True):
            yield path, a, b
    elif isinstance(a, (list, tuple)):
        if len(a) != len(b):
            yield path, len(a), len(b)
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                yield from differences(x, y, f"{path}[{i}]", tol)
    elif hasattr(a, "__dataclass_fields__"):
        fields = list(a.__dataclass_fields__)
        if fields and fields[0] == "key" and "value" in fields and str(a.key).endswith("(wall clock)"):
            return
        for name in fields:
            yield from differences(getattr(a, name), getattr(b, name), f"{path}.{name}", tol)
    elif isinstance(a, str) and isinstance(b, str) and _number(a) is not None and _number(b) is not None:
        yield from differences(_number(a), _number(b), path, tol)     # diagnostics values are formatted floats
    elif a != b:
        yield path, a, b


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("bag_a", type=Path)
    parser.add_argument("bag_b", type=Path)
    parser.add_argument("--tol", type=float, default=1e-9)
    args = parser.parse_args(argv)
    a, b = messages(args.bag_a), messages(args.bag_b)
    failed = sorted(set(a) ^ set(b))
    for topic in failed:
        print(f"{topic}: only in {'A' if topic in a else 'B'}")
    for topic in sorted(set(a) & set(b)):
        if len(a[topic]) != len(b[topic]):
            print(f"{topic}: {len(a[topic])} messages in A, {len(b[topic])} in B")
            failed.append(topic)
            continue
        diff = [d for k, (x, y) in enumerate(zip(a[topic], b[topic])) for d in differences(x, y, f"[{k}]", args.tol)]
        print(f"{topic}: {len(a[topic])} messages, {len(diff)} differences" + (f"; first {diff[0]}" if diff else ""))
        if diff:
            failed.append(topic)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
