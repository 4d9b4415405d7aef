#!/usr/bin/python3
"""Writes the sweep-spec fuzz corpus: tests/fuzz/corpus/NNN-<kind>.json and its index.

    /usr/bin/python3 tests/fuzz/make_corpus.py [--out DIR]

Deterministic (a fixed seed, no dependence on the clock, the machine or dict/set hashing):
running it again rewrites the same bytes. Each corpus file is a mutation of one of the
small valid specs in tests/fuzz/seeds/ (or, for the seed kind, a seed itself), written as
raw bytes: many are deliberately not valid JSON. corpus/INDEX.tsv gives, per file, its
kind, what the sweep must do with it (refuse: exit 2; run: exit 0; any: either) and what
the mutation is; fuzz_specs.py reads it. Standard library only.
"""

import argparse
import copy
import json
import os
import random
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SEED = 20240917
MAX_FILE = 1 << 20          # every corpus file stays under 1 MiB
MAX_CORPUS = 5 << 20        # and the whole corpus under 5 MiB
CANARY = 'touch "$SERVOBENCH_FUZZ_CANARY"'   # fuzz_specs.py fails a spec whose command ran


class Raw:
    """JSON text written as is (a number literal JSON cannot hold, a bad escape, ...)."""

    def __init__(self, text):
        self.text = text


class Pairs(list):
    """An object as a list of (key, value): it may hold a key twice."""


def dumps(v):
    if isinstance(v, Raw):
        return v.text
    if isinstance(v, Pairs):
        return "{" + ", ".join(json.dumps(k, ensure_ascii=False) + ": " + dumps(x) for k, x in v) + "}"
    if isinstance(v, dict):
        return "{" + ", ".join(json.dumps(k, ensure_ascii=False) + ": " + dumps(x) for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(dumps(x) for x in v) + "]"
    if isinstance(v, float) and v != v or v in (float("inf"), float("-inf")):
        raise ValueError("use Raw for non-finite numbers")
    return json.dumps(v, ensure_ascii=False)


def encode(v):
    return dumps(v).encode("utf-8") + b"\n"


def jpath(path):
    out = "$"
    for p in path:
        out += "[%d]" % p if isinstance(p, int) else "." + p
    return out


def get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def with_value(doc, path, value):
    d = copy.deepcopy(doc)
    get(d, path[:-1])[path[-1]] = value
    return d


def without(doc, path):
    d = copy.deepcopy(doc)
    del get(d, path[:-1])[path[-1]]
    return d


def with_pair(doc, path, key, value, first=False):
    """doc with the object at path given key: value a second time (after or before its own)."""
    d = copy.deepcopy(doc)
    obj = get(d, path)
    pairs = Pairs(obj.items())
    pairs.insert(0 if first else len(pairs), (key, value))
    if not path:
        return pairs
    get(d, path[:-1])[path[-1]] = pairs
    return d


def paths(v, prefix=()):
    """Every member and element below v, parents first; of a list of numbers only its first."""
    out = []
    if isinstance(v, dict):
        for k, c in v.items():
            out.append(prefix + (k,))
            out += paths(c, prefix + (k,))
    elif isinstance(v, list):
        numeric = all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)
        for i, c in enumerate(v[:1] if numeric else v):
            out.append(prefix + (i,))
            out += paths(c, prefix + (i,))
    return out


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def nested(depth, leaf, kind="array", key="a"):
    """depth levels of arrays (or objects {key: ...}) around leaf, as text."""
    if kind == "array":
        return "[" * depth + leaf + "]" * depth
    return ('{"%s": ' % key) * depth + leaf + "}" * depth


class Corpus:
    def __init__(self):
        self.entries = []   # (kind, bytes, expect, what, must_say)

    def add(self, kind, data, expect, what, must_say=""):
        assert expect in ("refuse", "run", "any"), expect
        if isinstance(data, str):
            data = data.encode("utf-8")
        elif not isinstance(data, bytes):
            data = encode(data)
        assert len(data) < MAX_FILE, (kind, what, len(data))
        assert "\t" not in what and "\n" not in what, what
        self.entries.append((kind, data, expect, what, must_say))


def load_seeds():
    seeds = {}
    for name in sorted(os.listdir(os.path.join(HERE, "seeds"))):
        if name.endswith(".json"):
            with open(os.path.join(HERE, "seeds", name), encoding="utf-8") as f:
                seeds[name[:-5]] = json.load(f)
    return seeds


# --------------------------------------------------------------------------- kinds

def kind_seed(c, seeds):
    for name, doc in seeds.items():
        c.add("seed", encode(doc), "run", "the seed %s as it is" % name)
    a = copy.deepcopy(seeds["pliers-blob2d"])
    a["repetitions"] = 1
    a["controllers"][0]["gains"] = {"from": 0.1, "to": 0.4, "count": 16}
    c.add("seed", a, "run", "pliers-blob2d with 16 gains: exactly --max-episodes 16 episodes")


# values of another type than the field's, by the field's type
WRONG = {
    "number": ["0.2", None, True, {}, [], {"value": 1}, [[0.2]], False],
    "string": [1, None, True, {}, [], ["pliers", "pliers"], 0.0, {"name": "x"}],
    "list": ["exact", 1, {}, None, True, 0.5, "[]"],
    "object": [[], "ideal", 1, None, False, [{}], 2.5],
}


def type_of(v):
    if is_number(v):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    if isinstance(v, dict):
        return "object"
    return "other"


def fields(seeds, want=lambda v: True):
    """Each distinct field of the seeds ($.controllers[].gains: one, whichever controller or
    seed has it), in order of first appearance, with every (seed, path) where it stands."""
    out = {}
    for name, doc in seeds.items():
        for path in paths(doc):
            if want(get(doc, path)):
                out.setdefault(re.sub(r"\[\d+\]", "[]", jpath(path)), []).append((name, path))
    return out


def kind_type(c, seeds, rng):
    turn = {k: rng.randrange(len(v)) for k, v in sorted(WRONG.items())}
    for field, where in fields(seeds, lambda v: type_of(v) in WRONG).items():
        name, path = where[rng.randrange(len(where))]
        t = type_of(get(seeds[name], path))
        value = WRONG[t][turn[t] % len(WRONG[t])]
        turn[t] += 1
        c.add("type", with_value(seeds[name], path, value), "any",
              "%s: %s %s replaced by %s" % (name, t, jpath(path), json.dumps(value)))
    # the whole spec's members all of one wrong type at once
    for name, doc in list(seeds.items())[:2]:
        for value in (None, "1"):
            d = {k: value for k in doc}
            c.add("type", d, "refuse", "%s: every top-level member %s" % (name, json.dumps(value)))


# out-of-range and non-finite-like numbers
RANGE = [Raw("1e309"), Raw("-1e309"), -1, 0, Raw("-0"), Raw("18446744073709551615"),
         Raw("9223372036854775808"), Raw("-9223372036854775809"), Raw("99999999999999999999999999"),
         1e300, -1e300, 2.5, Raw("1.0"), Raw("1e-400"), 5e-324, 2147483648, -2147483649, 4294967297,
         Raw("1E2"), 1e-9, 100000]


def kind_range(c, seeds, rng):
    order = list(range(len(RANGE)))
    rng.shuffle(order)
    k = 0
    for i, (field, where) in enumerate(fields(seeds, is_number).items()):
        for _ in range(1 + i % 2):
            name, path = where[rng.randrange(len(where))]
            value = RANGE[order[k % len(order)]]
            k += 1
            text = value.text if isinstance(value, Raw) else json.dumps(value)
            c.add("range", with_value(seeds[name], path, value), "any", "%s: %s = %s" % (name, jpath(path), text))
    # JSON has no NaN or infinity: these are not JSON
    a = seeds["pliers-blob2d"]
    for path, text in [(("repetitions",), "NaN"), (("goal_distance_m",), "Infinity"),
                       (("controllers", 0, "gains", 0), "-Infinity"), (("episode", "timeout_s"), "nan"),
                       (("start", "poses", 0, "rotation_deg"), "inf"), (("format",), "1e")]:
        c.add("range", with_value(a, path, Raw(text)), "refuse", "pliers-blob2d: %s = %s (not JSON)" % (jpath(path), text))


def kind_huge(c, seeds):
    a, b, cam, d = (seeds[n] for n in ("pliers-blob2d", "pliers-blob3d", "free-camera-ibvs", "free-camera-pbvs"))
    a1 = dict(copy.deepcopy(a), repetitions=1)
    def add(doc, what, expect="refuse"):
        c.add("huge", doc, expect, what)
    bb = copy.deepcopy(b)
    del bb["seeds"]
    add(dict(bb, repetitions=10000), "pliers-blob3d: repetitions 10000 (coarse noise: 40000 episodes)")
    add(dict(copy.deepcopy(d), repetitions=10000), "free-camera-pbvs: repetitions 10000 (pixel noise: 6e4 episodes)")
    add(dict(copy.deepcopy(b), seeds=list(range(1, 10001))), "pliers-blob3d: a list of 10000 seeds")
    add(with_value(b, ("start", "sampled", "count"), 10000), "pliers-blob3d: sampled start count 10000")
    x = with_value(bb, ("start", "sampled", "count"), 10000)
    x["repetitions"] = 10000
    add(x, "pliers-blob3d: sampled count 10000 x repetitions 10000 (2e8 episodes)")
    add(with_value(a1, ("start",), {"sampled": {"count": 10000}}), "pliers-blob2d: sampled start count 10000")
    add(dict(copy.deepcopy(cam), start={"sampled": {"count": 10000}}), "free-camera-ibvs: sampled start count 10000")
    add(with_value(a1, ("controllers", 0, "gains"), {"from": 0.01, "to": 1.0, "count": 1000}),
        "pliers-blob2d: a gain range of count 1000")
    add(with_value(a1, ("controllers", 0, "gains"), [round(0.01 + i * 0.0002, 6) for i in range(5000)]),
        "pliers-blob2d: a list of 5000 gains")
    add(with_value(a1, ("controllers", 0, "gains"), [[round(0.01 + i * 0.001, 6)] * 6 for i in range(1000)]),
        "pliers-blob2d: a list of 1000 gain 6-vectors")
    add(with_value(b, ("controllers", 0, "gains", "scale"), {"from": 1, "to": 8, "count": 1000, "spacing": "log"}),
        "pliers-blob3d: a scale range of count 1000")
    add(dict(copy.deepcopy(a1), goal_distance_m={"from": 0.2, "to": 0.5, "count": 1000}),
        "pliers-blob2d: goal_distance_m range of count 1000")
    add(dict(copy.deepcopy(a1), calibration=[{"name": "c%d" % i, "preset": "coarse", "principal_px": i * 0.001}
                                             for i in range(1000)]),
        "pliers-blob2d: 1000 calibrations")
    add(dict(copy.deepcopy(d), perturbation=[{"pixel_noise_px": round(0.001 * (i + 1), 6)} for i in range(1000)]),
        "free-camera-pbvs: 1000 perturbations")
    add(dict(copy.deepcopy(cam), canonical=[{"task": "optical_axis_rotation", "amount": round(1 + 0.1 * i, 3)}
                                            for i in range(1000)]),
        "free-camera-ibvs: 1000 canonical tasks")
    add(with_value(a1, ("start",), {"poses": [{"rotation_deg": round(i * 0.04, 3)} for i in range(2000)]}),
        "pliers-blob2d: 2000 start poses")
    add(dict(copy.deepcopy(a1), controllers=[{"name": "blob2d", "gains": [round(0.01 + i * 0.001, 6)]}
                                             for i in range(1000)]),
        "pliers-blob2d: 1000 controller entries")
    x = dict(copy.deepcopy(a1), calibration=[{"name": "c%d" % i, "preset": "coarse", "principal_px": i * 0.001}
                                             for i in range(1000)])
    x["goal_distance_m"] = {"from": 0.2, "to": 0.5, "count": 1000}
    add(x, "pliers-blob2d: 1000 calibrations x goal_distance_m range of 1000 (1e6 episodes)")
    add(with_value(a1, ("controllers", 0, "gains"), {"from": 0.01, "to": 1.0, "count": 1001}),
        "pliers-blob2d: a gain range of count 1001 (over its limit)")
    add(with_value(b, ("start", "sampled", "count"), 10001), "pliers-blob3d: sampled start count 10001 (over its limit)")
    add(dict(copy.deepcopy(a), repetitions=10001), "pliers-blob2d: repetitions 10001 (over its limit)")
    add(dict(copy.deepcopy(a), repetitions=10000),
        "pliers-blob2d: repetitions 10000 of one exact episode (collapsed to 1, or refused)", "any")
    add(with_value(a1, ("controllers", 0, "gains"), {"from": 0.1, "to": 0.4, "count": 17}),
        "pliers-blob2d: 17 gains, one over --max-episodes 16")


def kind_deep(c, seeds):
    a = seeds["pliers-blob2d"]
    def add(text, what):
        c.add("deep", text, "refuse", what)
    for n in (100, 1000, 100000):
        add(nested(n, "1") + "\n", "the whole spec: arrays nested %d deep" % n)
        add(nested(n, "1", "object", "") + "\n", "the whole spec: objects nested %d deep" % n)
        add(encode(with_value(a, ("controllers", 0, "gains"), Raw(nested(n, "0.2")))),
            "pliers-blob2d: $.controllers[0].gains arrays nested %d deep" % n)
        add(encode(dict(copy.deepcopy(a), deep=Raw(nested(n, "null")))),
            "pliers-blob2d: an unknown key holding arrays nested %d deep" % n)
    for n in (100, 1000):
        add(encode(with_value(a, ("episode", "perturbation"), Raw(nested(n, "{}", "object", "pixel_noise_px")))),
            "pliers-blob2d: $.episode.perturbation objects nested %d deep" % n)
        add(encode(with_value(a, ("name",), Raw(nested(n, '"x"')))), "pliers-blob2d: $.name arrays nested %d deep" % n)
    add(encode(with_value(a, ("episode", "perturbation"), Raw(nested(100000, "1")))),
        "pliers-blob2d: $.episode.perturbation arrays nested 100000 deep")
    add(encode(with_value(a, ("calibration", 0), Raw(nested(1000, '"exact"', "object", "preset")))),
        "pliers-blob2d: $.calibration[0] objects nested 1000 deep")
    add(encode(dict(copy.deepcopy(a), plugins=Raw(nested(1000, '"x.so"')))), "pliers-blob2d: $.plugins nested 1000 deep")
    add(encode(with_value(a, ("start", "poses", 0), Raw(nested(1000, "[{}]" , "object", "axis")))),
        "pliers-blob2d: $.start.poses[0] objects nested 1000 deep")
    add('[{"a": ' * 1000 + "1" + "}]" * 1000 + "\n", "the whole spec: arrays and objects alternating 2000 deep")
    add("[" * 100000 + "\n", "the whole spec: 100000 unclosed arrays")
    add('{"format": 1, "controllers": ' + "[" * 50000 + "\n", "pliers: 50000 unclosed arrays in $.controllers")


def kind_unicode(c, seeds):
    a, b, cam = seeds["pliers-blob2d"], seeds["pliers-blob3d"], seeds["free-camera-ibvs"]
    text_a = dumps(a)
    def add(doc, expect, what):
        c.add("unicode", doc, expect, what)
    add(with_value(a, ("name",), "スイープ-ファズ"), "any", "$.name in Japanese")
    add(with_value(cam, ("name",), "🤖🦾 sweep 🔥"), "any", "$.name of emoji")
    add(with_value(a, ("name",), "\u0000"), "any", "$.name a lone NUL (\\u0000)")
    add(with_value(b, ("name",), "fuzz\u0000hidden"), "any", "$.name with a NUL inside")
    add(with_value(a, ("name",), "\u202egnirts desrever"), "any", "$.name with a right-to-left override")
    add(with_value(a, ("name",), "line one\nline two"), "any", "$.name with a newline")
    add(with_value(a, ("name",), "e\u0301\u0301\u0301\u0301"), "any", "$.name of stacked combining marks")
    add(with_value(a, ("name",), "é" * 100000), "any", "$.name of 100000 non-ASCII characters")
    add(with_value(b, ("calibration", 0, "name"), "калибровка"), "any", "$.calibration[0].name in Cyrillic")
    add(with_value(a, ("name",), Raw('"\\ud83e\\udd16 escaped pair"')), "any", "$.name a surrogate pair as escapes")
    add(dict(copy.deepcopy(a), **{"naïve": 1}), "refuse", "an unknown non-ASCII key")
    add(dict(copy.deepcopy(a), **{"🦾": {}}), "refuse", "an unknown emoji key")
    add(dict(copy.deepcopy(a), **{"format\u0000": 1}), "refuse", "an unknown key format\\u0000")
    add(with_pair(a, ("episode",), "timeout_s\u0000x", 5), "refuse", "an unknown key timeout_s\\u0000x in $.episode")
    add(with_value(a, ("controllers", 0, "name"), "blob2d\u0000"), "refuse", "controller blob2d\\u0000")
    add(with_value(a, ("scenario",), "pliers\u0000"), "refuse", "scenario pliers\\u0000")
    add(with_value(a, ("scenario",), "ｐｌｉｅｒｓ"), "refuse", "scenario in fullwidth letters")
    add(with_value(a, ("controllers", 0, "name"), "blоb2d"), "refuse", "controller blob2d with a Cyrillic o")
    add(with_value(a, ("calibration", 0), "exact\u0000"), "refuse", "calibration exact\\u0000")
    add(with_value(a, ("episode", "perception"), "ideal\u0000"), "refuse", "perception ideal\\u0000")
    add(dict(copy.deepcopy(a), **{"bad\nkey": 1}), "refuse", "an unknown key with a newline in it (one line still)")
    add(with_value(a, ("controllers", 0, "name"), "blob\n2d"), "refuse", "a controller name with a newline (one line still)")
    raw = text_a.replace('"fuzz-pliers-blob2d"', '"fuzz\\ud800"')
    add(raw + "\n", "refuse", "$.name with a lone high surrogate escape")
    add(text_a.replace('"fuzz-pliers-blob2d"', '"\\udc00fuzz"') + "\n", "refuse", "$.name with a lone low surrogate escape")
    enc = text_a.encode("utf-8")
    for bad, what in [(b"\xff", "an 0xff byte"), (b"\xc0\xaf", "an overlong encoding"),
                      (b"\xed\xa0\x80", "a UTF-8-encoded surrogate"), (b"\xe2\x82", "a cut 3-byte sequence"),
                      (b"caf\xe9", "Latin-1 e-acute"), (b"\x80", "a lone continuation byte")]:
        add(enc.replace(b"fuzz-pliers-blob2d", b"fuzz" + bad) + b"\n", "refuse", "invalid UTF-8 in $.name: " + what)
    add(enc.replace(b'"repetitions"', b'"repetitions\xfe"', 1) + b"\n", "refuse", "invalid UTF-8 in a key")
    add(b"\xff" + enc + b"\n", "refuse", "an 0xff byte before the spec")
    add(enc[:-1] + b"\xf0\x9f\xa6\xbe}\n", "refuse", "an emoji outside any string")
    add(b"\xef\xbb\xbf" + enc + b"\n", "any", "a UTF-8 byte-order mark before the spec")
    add(b"\xff\xfe" + text_a.encode("utf-16-le"), "refuse", "the spec in UTF-16LE with its byte-order mark")
    add(enc.replace(b"fuzz-pliers-blob2d", b"fuzz\x00raw"), "refuse", "a raw NUL byte inside $.name")
    add(enc.replace(b"fuzz-pliers-blob2d", b"fuzz\traw"), "refuse", "a raw tab inside $.name")


def kind_dupkey(c, seeds):
    a, b, cam, d = (seeds[n] for n in ("pliers-blob2d", "pliers-blob3d", "free-camera-ibvs", "free-camera-pbvs"))
    def add(doc, what):
        c.add("dupkey", doc, "refuse", what)
    add(with_pair(a, (), "format", 1), "pliers-blob2d: $.format twice, the same value")
    add(with_pair(a, (), "scenario", "free_camera", first=True), "pliers-blob2d: $.scenario twice: free_camera, then pliers")
    add(with_pair(cam, (), "scenario", "pliers"), "free-camera-ibvs: $.scenario twice: free_camera, then pliers")
    add(with_pair(a, (), "controllers", [{"name": "blob3d", "gains": [[0.1] * 6]}], first=True), "pliers-blob2d: $.controllers twice")
    add(with_pair(a, (), "name", "other"), "pliers-blob2d: $.name twice")
    add(with_pair(a, ("controllers", 0), "gains", [0.3]), "pliers-blob2d: $.controllers[0].gains twice")
    add(with_pair(a, ("controllers", 0), "name", "blob3d", first=True), "pliers-blob2d: $.controllers[0].name twice: blob3d, blob2d")
    add(with_pair(a, ("episode",), "perception", "rendered", first=True), "pliers-blob2d: $.episode.perception twice: rendered, ideal")
    add(with_pair(a, ("episode",), "timeout_s", 5), "pliers-blob2d: $.episode.timeout_s twice")
    add(with_pair(a, ("start", "poses", 0), "rotation_deg", 20), "pliers-blob2d: $.start.poses[0].rotation_deg twice")
    add(with_pair(d, ("controllers", 0, "gains"), "count", 1000, first=True),
        "free-camera-pbvs: $.controllers[0].gains.count twice (1000, then 2)")
    add(with_pair(d, ("perturbation", 1), "pixel_noise_px", 0.5), "free-camera-pbvs: $.perturbation[1].pixel_noise_px twice")
    add(with_pair(b, ("calibration", 0), "preset", "exact"), "pliers-blob3d: $.calibration[0].preset twice")
    add(with_pair(b, ("start", "sampled"), "count", 1), "pliers-blob3d: $.start.sampled.count twice")
    add(with_pair(cam, ("canonical", 0), "task", "general"), "free-camera-ibvs: $.canonical[0].task twice")
    x = with_pair(a, (), "repetitions", 1)
    x.append(("repetitions", 3))
    add(x, "pliers-blob2d: $.repetitions three times")
    add(dumps(a).replace('"format": 1', '"format": 1, "\\u0066ormat": 1', 1) + "\n",
        "pliers-blob2d: $.format twice, once spelled with an escape")


def kind_unknown(c, seeds):
    a, b, cam, d = (seeds[n] for n in ("pliers-blob2d", "pliers-blob3d", "free-camera-ibvs", "free-camera-pbvs"))
    def add(doc, what):
        c.add("unknown", doc, "refuse", what)
    for key in ("formatt", "controller", "", "__proto__", "seed"):
        add(dict(copy.deepcopy(a), **{key: 1}), "an unknown top-level key %s" % json.dumps(key))
    add(dict(copy.deepcopy(cam), target_pose={"t_m": [0, 0, 0.5]}), "free-camera-ibvs: an unknown key target_pose")
    add(dict(copy.deepcopy(cam), start_pose=1), "free-camera-ibvs: an unknown key start_pose")
    add(with_pair(a, ("episode",), "timeout", 5), "an unknown key in $.episode")
    add(with_pair(a, ("controllers", 0), "gain", 0.2), "an unknown key in $.controllers[0]")
    add(with_pair(cam, ("controllers", 0), "lambda", 0.2), "free-camera-ibvs: an unknown key in $.controllers[0]")
    add(with_pair(a, ("start", "poses", 0), "rotation", 10), "an unknown key in $.start.poses[0]")
    add(with_pair(a, ("start",), "pose", {}), "an unknown key in $.start")
    add(with_pair(b, ("start", "sampled"), "counts", 2), "an unknown key in $.start.sampled")
    add(with_pair(d, ("controllers", 0, "gains"), "step", 0.1), "an unknown key in a gain range")
    add(with_pair(b, ("controllers", 0, "gains"), "offset", 1), "an unknown key beside base and scale")
    add(with_pair(b, ("controllers", 0, "gains", "scale"), "spacing_", "log"), "an unknown key in a scale range")
    add(with_pair(d, ("perturbation", 1), "pixel_noise", 1), "an unknown key in $.perturbation[1]")
    add(with_pair(b, ("calibration", 0), "principal", 2), "an unknown key in $.calibration[0]")
    add(with_pair(cam, ("canonical", 0), "amount_deg", 30), "an unknown key in $.canonical[0]")
    add(with_value(a, ("episode", "perturbation"), {"pixel_noise": 1}), "an unknown key in $.episode.perturbation")


# keys whose loss leaves a spec that renders or runs for minutes: not removed
PROTECTED = {("episode",), ("episode", "perception"), ("episode", "timeout_s")}
REQUIRED = {("format",), ("controllers",)}


def kind_missing(c, seeds, rng):
    for field, where in fields(seeds).items():
        name, path = where[rng.randrange(len(where))]
        doc = seeds[name]
        if path in PROTECTED or isinstance(path[-1], int):
            continue
        key = path[-1]
        required = (path in REQUIRED or key in ("name", "gains") and path[:1] == ("controllers",) and len(path) == 3
                    or key in ("from", "to", "count", "base", "scale", "poses", "sampled") and len(path) > 1)
        c.add("missing", without(doc, path), "refuse" if required else "any", "%s: %s removed" % (name, jpath(path)))
    for path, name in [(("controllers",), "pliers-blob2d"), (("controllers", 0, "gains"), "pliers-blob2d"),
                       (("calibration",), "pliers-blob3d"), (("start", "poses"), "pliers-blob2d"),
                       (("start", "poses", 0, "axis"), "pliers-blob2d"), (("seeds",), "pliers-blob3d"),
                       (("canonical",), "free-camera-ibvs"), (("perturbation",), "free-camera-pbvs"),
                       (("controllers", 0, "gains", "base"), "pliers-blob3d")]:
        c.add("missing", with_value(seeds[name], path, []), "refuse", "%s: %s emptied" % (name, jpath(path)))
    c.add("missing", with_value(seeds["free-camera-pbvs"], ("controllers", 0, "gains"), {}), "refuse",
          "free-camera-pbvs: $.controllers[0].gains an empty object")
    c.add("missing", {"format": 1}, "refuse", "only $.format")
    c.add("missing", {"controllers": [{"name": "blob2d", "gains": [0.2]}]}, "refuse", "only $.controllers")


def kind_truncated(c, seeds, rng):
    for name, doc in seeds.items():
        data = encode(doc)
        end = data.rindex(b"}")
        cuts = sorted(set([1] + [rng.randrange(2, end) for _ in range(2)]))
        for cut in cuts:
            c.add("truncated", data[:cut], "refuse", "%s cut after %d of %d bytes" % (name, cut, len(data)))
    data = encode(seeds["pliers-blob2d"])
    for marker, what in [(b'"fuzz-pl', "inside a string"), (b'"goal_distance_m": 0.', "inside a number"),
                         (b'"episode": {', "after an opening brace"), (b'"repetitions":', "after a colon")]:
        i = data.index(marker) + len(marker)
        c.add("truncated", data[:i], "refuse", "pliers-blob2d cut %s" % what)
    uni = encode(with_value(seeds["pliers-blob2d"], ("name",), "🤖x"))
    i = uni.index("🤖".encode("utf-8")) + 2
    c.add("truncated", uni[:i], "refuse", "cut inside a 4-byte UTF-8 character")
    esc = dumps(seeds["pliers-blob2d"]).replace('"fuzz-pliers-blob2d"', '"fuzz\\u00e9"').encode()
    c.add("truncated", esc[:esc.index(b"\\u00") + 4], "refuse", "cut inside a \\u escape")
    c.add("truncated", data[:-2], "refuse", "pliers-blob2d without its closing brace")


def kind_empty(c):
    for data, what in [(b"", "an empty file"), (b" ", "one space"), (b"\n\n", "two newlines"),
                       (b"\t \r\n", "whitespace only"), (b"\xef\xbb\xbf", "a byte-order mark only"),
                       (b"\x00", "one NUL byte")]:
        c.add("empty", data, "refuse", what)


def kind_bare(c, seeds):
    a = dumps(seeds["pliers-blob2d"])
    for text, what in [("[]", "an empty array"), ("{}", "an empty object"), ("[" + a + "]", "the spec inside an array"),
                       ("1", "a number"), ("-0", "minus zero"), ("1e309", "a number out of range"),
                       ('"pliers"', "a string"), ("true", "true"), ("null", "null"),
                       (json.dumps(a), "the spec as a JSON string"), ("18446744073709551615", "2^64 - 1"),
                       ("[1, 2, 3]", "an array of numbers")]:
        c.add("bare", text + "\n", "refuse", "the whole spec: " + what)


def kind_syntax(c, seeds):
    a = dumps(seeds["pliers-blob2d"])
    def add(text, what):
        assert text != a
        c.add("syntax", text + "\n", "refuse", what)
    add(a[:-1] + ",}", "a trailing comma in an object")
    add(a.replace("[0.2]", "[0.2,]"), "a trailing comma in a list")
    add("// a comment\n" + a, "a // comment")
    add(a.replace('"format": 1,', '"format": 1, /* format */'), "a /* */ comment")
    add(a.replace('"scenario": "pliers"', "'scenario': 'pliers'"), "single quotes")
    add(a.replace('"format": 1', "format: 1"), "an unquoted key")
    add(a.replace('"repetitions": 2', '"repetitions": 0x2'), "a hex number")
    add(a.replace('"repetitions": 2', '"repetitions": 02'), "a leading zero")
    add(a.replace('"repetitions": 2', '"repetitions": +2'), "a plus sign")
    add(a.replace('"goal_distance_m": 0.3', '"goal_distance_m": .3'), "a number without its leading 0")
    add(a.replace('"goal_distance_m": 0.3', '"goal_distance_m": 3.'), "a number ending in a point")
    add(a + a, "two specs one after the other")
    add(a + " x", "trailing garbage")
    # the JSON reader takes a NUL for the end of its input: what follows one is not read
    c.add("syntax", a + "\x00\n", "any", "a NUL byte after the spec (read as the end of input)")
    c.add("syntax", a + "\x00 garbage {\n", "any", "a NUL byte and garbage after the spec (read as the end of input)")
    add(a.replace('"format": 1', '"format" 1'), "a missing colon")
    add(a.replace('"format": 1,', '"format": 1'), "a missing comma")
    add(a.replace('"interaction": "current"', '"interaction": True'), "Python's True")
    add(a.replace('"interaction": "current"', '"interaction": None'), "Python's None")
    add(a.replace('"name": "fuzz-pliers-blob2d"', '"name": "fuzz\\x41"'), "a \\x escape")
    add(a.replace('"name": "fuzz-pliers-blob2d"', '"name": "fuzz\\u12"'), "a short \\u escape")


def kind_names(c, seeds):
    a, b, cam, d = (seeds[n] for n in ("pliers-blob2d", "pliers-blob3d", "free-camera-ibvs", "free-camera-pbvs"))
    def add(doc, what):
        c.add("names", doc, "refuse", what)
    for s in ("plier", "", "pliers ", "../pliers"):
        add(with_value(a, ("scenario",), s), "unknown scenario %s" % json.dumps(s))
    for n in ("blob4d", "", "Blob2d", "projection_jacobian", "external"):
        add(with_value(a, ("controllers", 0, "name"), n), "pliers: controller %s" % json.dumps(n))
    add(with_value(cam, ("controllers", 0, "name"), "blob2d_"), "free-camera-ibvs: an unknown controller")
    add(with_value(cam, ("controllers", 0, "name"), "broyden"), "free-camera-ibvs: a TCP law on a twist scenario")
    for cal in ("fine", "", "Exact"):
        add(with_value(a, ("calibration", 0), cal), "unknown calibration %s" % json.dumps(cal))
    add(with_value(b, ("calibration", 0, "preset"), "nope"), "unknown calibration preset nope")
    add(with_value(a, ("episode", "perception"), "perfect"), "unknown perception")
    add(with_value(a, ("controllers", 0, "interaction"), "currentt"), "unknown interaction")
    add(with_value(a, ("controllers", 0, "angle_unit"), "grad"), "unknown angle_unit")
    add(with_value(cam, ("canonical", 0, "task"), "spin"), "unknown canonical task")
    add(with_value(b, ("controllers", 0, "gains", "scale", "spacing"), "exp"), "unknown range spacing")
    add(with_value(d, ("perturbation", 1), {"dropout": 0.1, "on_dropout": "pause"}), "unknown on_dropout")
    add(with_pair(cam, ("controllers", 0), "depth", "guess"), "unknown point_ibvs depth")
    add(with_pair(cam, ("controllers", 0), "cameras", "trinocular"), "unknown point_ibvs cameras")


def kind_plugin(c, seeds):
    a, cam = seeds["pliers-blob2d"], seeds["free-camera-ibvs"]
    def add(doc, what, must_say="--allow-plugins", expect="refuse"):
        c.add("plugin", doc, expect, what, must_say)
    for plugins, what in [(["libweighted_blob2d.so"], "a relative path that does not exist"),
                          (["/nonexistent/libfuzz.so"], "an absolute path that does not exist"),
                          (["../../../build/tests/plugins/libtest_plugins.so"], "a path into the build"),
                          (["/lib/x86_64-linux-gnu/libc.so.6"], "the C library"),
                          (["/bin/sh"], "a program"),
                          ([""], "an empty path"),
                          (["a.so", "b.so"], "two")]:
        add(dict(copy.deepcopy(a), plugins=plugins), "pliers-blob2d: plugins %s" % what)
    x = dict(copy.deepcopy(a), plugins=["libweighted_blob2d.so"])
    x["controllers"] = [{"name": "weighted_blob2d", "gains": [0.2]}]
    add(x, "pliers-blob2d: a plug-in and the law it would register")
    add(dict(copy.deepcopy(cam), plugins=["libfuzz.so"]), "free-camera-ibvs: a plug-in")
    add(dict(copy.deepcopy(a), plugins="libfoo.so"), "plugins a string, not a list", "")
    add(dict(copy.deepcopy(a), plugins=[1]), "plugins [1]", "")
    add(dict(copy.deepcopy(a), plugins=[None]), "plugins [null]", "")
    add(dict(copy.deepcopy(a), plugins={"path": "x.so"}), "plugins an object", "")
    add(dict(copy.deepcopy(a), plugins=[]), "plugins an empty list (nothing to load)", "", "any")


def kind_command(c, seeds):
    a, cam, d = seeds["pliers-blob2d"], seeds["free-camera-ibvs"], seeds["free-camera-pbvs"]
    ext = {"name": "external", "gains": [0.2], "command": CANARY}
    def add(doc, what, must_say="--allow-commands"):
        c.add("command", doc, "refuse", what, must_say)
    add(with_value(a, ("controllers",), [ext]), "pliers-blob2d: an external law's command")
    add(with_value(cam, ("controllers",), [ext]), "free-camera-ibvs: an external law's command")
    add(with_value(a, ("controllers",), [dict(ext, command=["/bin/true", CANARY])]), "a sweep of two commands")
    add(with_value(a, ("controllers",), [dict(ext, timeout_s=0.5, command="/bin/sh -c '%s'" % CANARY)]),
        "a command through sh -c, with a timeout")
    add(with_value(a, ("controllers",), [{"name": "blob2d", "gains": [0.2]}, ext]), "a built-in law, then an external one")
    add(with_value(d, ("controllers", 1), ext), "free-camera-pbvs: an external law among others")
    add(with_value(a, ("controllers",), [dict(ext, command="true\n" + CANARY)]),
        "a command with a newline in it (one line still)")
    add(with_value(a, ("controllers",), [dict(ext, command="\u0000" + CANARY)]), "a command behind a NUL")
    add(with_value(a, ("controllers",), [{"name": "blob2d", "gains": [0.2], "command": CANARY}]),
        "a command on a built-in law", "")
    add(with_value(a, ("controllers",), [{"name": "external", "gains": [0.2]}]), "an external law without a command", "")
    add(with_value(a, ("controllers",), [dict(ext, command="")]), "an external law with an empty command", "")
    add(with_value(a, ("controllers",), [dict(ext, command=None)]), "an external law with a null command", "")


def build(rng):
    seeds = load_seeds()
    assert sorted(seeds) == ["free-camera-ibvs", "free-camera-pbvs", "pliers-blob2d", "pliers-blob3d"], sorted(seeds)
    c = Corpus()
    kind_seed(c, seeds)
    kind_type(c, seeds, rng)
    kind_range(c, seeds, rng)
    kind_huge(c, seeds)
    kind_deep(c, seeds)
    kind_unicode(c, seeds)
    kind_dupkey(c, seeds)
    kind_unknown(c, seeds)
    kind_missing(c, seeds, rng)
    kind_truncated(c, seeds, rng)
    kind_empty(c)
    kind_bare(c, seeds)
    kind_syntax(c, seeds)
    kind_names(c, seeds)
    kind_plugin(c, seeds)
    kind_command(c, seeds)
    return c


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(HERE, "corpus"), help="the corpus folder (default: %(default)s)")
    args = parser.parse_args()
    corpus = build(random.Random(SEED))
    total = sum(len(e[1]) for e in corpus.entries)
    assert total < MAX_CORPUS, total
    os.makedirs(args.out, exist_ok=True)
    # the previous corpus goes: only what this script writes is there
    for name in os.listdir(args.out):
        if name.endswith(".json") or name == "INDEX.tsv":
            os.remove(os.path.join(args.out, name))
    index = ["# file\tkind\texpect\tmust_say\twhat (written by make_corpus.py; expect: refuse = exit 2, "
             "run = exit 0, any = either)"]
    counts = {}
    for n, (kind, data, expect, what, must_say) in enumerate(corpus.entries):
        name = "%03d-%s.json" % (n, kind)
        with open(os.path.join(args.out, name), "wb") as f:
            f.write(data)
        index.append("\t".join([name, kind, expect, must_say, what]))
        counts[kind] = counts.get(kind, 0) + 1
    with open(os.path.join(args.out, "INDEX.tsv"), "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(index) + "\n")
    print("make_corpus: %d specs, %d bytes in %s (%s)" % (
        len(corpus.entries), total, args.out, ", ".join("%s %d" % kv for kv in counts.items())))


if __name__ == "__main__":
    sys.exit(main())
