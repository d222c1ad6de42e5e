"""Peer for the interop tests: loads the Python classes lcm-gen emitted into
PPATH and reports what the official code says about types and bytes.

  lcm_peer.py PPATH fingerprints TYPE...      -> "TYPE HEX" per line
  lcm_peer.py PPATH roundtrip TYPE HEXFILE    -> JSON {"value": ..., "hex": ...}
"""
import importlib
import json
import sys


def load(ppath, full):
    sys.path.insert(0, ppath)
    pkg, name = full.rsplit(".", 1)
    mod = importlib.import_module(pkg + "." + name)
    return getattr(mod, name)


def normalise(v):
    """lcm-gen 1.3.1 decodes boolean arrays into Python 3 `map` objects,
    which its own encoder cannot slice; turn them into lists."""
    if isinstance(v, map):
        return list(v)
    if isinstance(v, list):
        return [normalise(x) for x in v]
    if isinstance(v, tuple):
        return tuple(normalise(x) for x in v)
    if hasattr(v, "__slots__"):
        for k in v.__slots__:
            setattr(v, k, normalise(getattr(v, k)))
    return v


def to_json(v):
    if isinstance(v, (bytes, bytearray)):
        return list(v)
    if isinstance(v, (list, tuple)):
        return [to_json(x) for x in v]
    if hasattr(v, "__slots__"):
        return {k: to_json(getattr(v, k)) for k in v.__slots__}
    return v


def main():
    ppath, mode = sys.argv[1], sys.argv[2]
    if mode == "fingerprints":
        for full in sys.argv[3:]:
            cls = load(ppath, full)
            print(full, cls._get_packed_fingerprint().hex())
    elif mode == "roundtrip":
        cls = load(ppath, sys.argv[3])
        data = bytes.fromhex(open(sys.argv[4]).read().strip())
        msg = normalise(cls.decode(data))
        print(json.dumps({"value": to_json(msg), "hex": msg.encode().hex()}))
    else:
        raise SystemExit("unknown mode " + mode)


main()
