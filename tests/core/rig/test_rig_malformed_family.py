"""Malformed rig files as users and other tools make them: a seeded family of single mutations
of a valid rig (a key left out, a value of the wrong type, NaN/Inf, negative power, frames out
of order, an id twice, a direction that is no unit vector). Each is refused with one RigError
that names the file and the exact field, never another exception; a file saved with a UTF-8
byte-order mark reads; JSON nested too deeply is refused, not a RecursionError."""
import copy
import json
import math

import numpy as np
import pytest

from vem_lights.core.rig.format import read_rig
from vem_lights.core.rig.validate import RigError

pytestmark = pytest.mark.fault

SEED = 1217


def valid(frames=4, lights=5):
    rng = np.random.default_rng(3)
    d = rng.normal(size=(frames, lights, 3))
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    return {"format": "vem-lights-rig", "version": 1, "fps": 30.0, "delay_frames": 4.0, "source": {},
            "frames": [{"index": f, "time": f / 30.0, "black": False,
                        "lights": [{"id": 3 * j, "direction": d[f, j].tolist(),
                                    "rgb": [0.5, 0.4, 0.3], "solid_angle": 0.2} for j in range(lights)]}
                       for f in range(frames)]}


WRONG = {"a string": "1", "null": None, "a list": [1], "an object": {"x": 1}, "true": True,
         "NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def mutations(rng, count):
    """(name, doc, field that must be named) for ``count`` random single mutations."""
    out = []
    for _ in range(count):
        doc = valid()
        f, j = int(rng.integers(4)), int(rng.integers(5))
        fr, light = doc["frames"][f], doc["frames"][f]["lights"][j]
        kind = rng.choice(["drop", "wrong", "order", "twice", "direction", "negative", "top"])
        if kind == "drop":
            key = str(rng.choice(["index", "time", "id", "direction", "rgb", "solid_angle"]))
            where = f"frames[{f}].{key}" if key in ("index", "time") else f"frames[{f}].lights[{j}].{key}"
            (fr if key in ("index", "time") else light).pop(key)
        elif kind == "wrong":
            key = str(rng.choice(["index", "time", "id", "direction", "rgb", "solid_angle"]))
            label = str(rng.choice(list(WRONG)))
            if key in ("direction", "rgb") and rng.random() < 0.5:
                c = int(rng.integers(3))
                light[key][c] = WRONG[label]
                where = f"frames[{f}].lights[{j}].{key}"      # [c] or the vector itself
            else:
                (fr if key in ("index", "time") else light)[key] = WRONG[label]
                where = f"frames[{f}].{key}" if key in ("index", "time") else f"frames[{f}].lights[{j}].{key}"
            kind = f"{key} {label}"
        elif kind == "order":
            g = int(rng.integers(1, 4))
            key = str(rng.choice(["index", "time"]))
            doc["frames"][g][key] = doc["frames"][g - 1][key]
            where = f"frames[{g}].{key}"
        elif kind == "twice":
            k = (j + 1) % 5
            fr["lights"][k]["id"] = light["id"]
            where = f"frames[{f}].lights[{max(j, k)}].id"
        elif kind == "direction":
            light["direction"] = [float(v) * float(rng.choice([0.0, 0.5, 2.0])) for v in light["direction"]]
            where = f"frames[{f}].lights[{j}].direction"
        elif kind == "negative":
            c = int(rng.integers(3))
            light["rgb"][c] = -float(rng.uniform(1e-6, 10))
            where = f"frames[{f}].lights[{j}].rgb[{c}]"
        else:
            key = str(rng.choice(["fps", "delay_frames", "format", "version", "frames"]))
            doc[key] = WRONG[str(rng.choice(["a string", "null", "NaN", "an object"]))]
            where = key
        out.append((str(kind), doc, where))
    return out


def test_every_single_mutation_is_one_error_naming_the_field(tmp_path):
    rng = np.random.default_rng(SEED)
    for k, (kind, doc, where) in enumerate(mutations(rng, 240)):
        p = tmp_path / f"m{k}.json"
        p.write_text(json.dumps(doc))          # NaN / Infinity as JSON writers spell them
        try:
            read_rig(str(p))
        except RigError as exc:
            msg = str(exc)
            assert msg.startswith(f"{p}: {where}"), f"seed {SEED} case {k} ({kind}): {msg!r} does not name {where}"
        except Exception as exc:   # noqa: BLE001 - the point: nothing but RigError
            pytest.fail(f"seed {SEED} case {k} ({kind}): {type(exc).__name__}: {exc}")
        else:
            pytest.fail(f"seed {SEED} case {k} ({kind}): a rig with a bad {where} was read")


def test_numbers_beyond_float_and_byte_order_mark_and_deep_nesting(tmp_path):
    doc = valid()
    text = json.dumps(doc).replace('"solid_angle": 0.2', '"solid_angle": 1e400', 1)
    p = tmp_path / "huge.json"
    p.write_text(text)
    with pytest.raises(RigError, match=r"frames\[0\]\.lights\[0\]\.solid_angle: inf is not a finite number"):
        read_rig(str(p))
    bom = tmp_path / "bom.json"
    bom.write_text(json.dumps(doc), encoding="utf-8-sig")     # what Windows editors save
    _, frames = read_rig(str(bom))
    assert len(frames) == 4 and frames[2][2].ids.tolist() == [0, 3, 6, 9, 12]
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200000 + "]" * 200000)
    with pytest.raises(RigError, match=r"deep.json: not a rig file \(JSON nested too deeply"):
        read_rig(str(deep))
    again = copy.deepcopy(doc)
    again["frames"][1]["lights"] = []           # a frame without lights is a valid rig
    p2 = tmp_path / "empty_frame.json"
    p2.write_text(json.dumps(again))
    assert len(read_rig(str(p2))[1][1][2]) == 0
