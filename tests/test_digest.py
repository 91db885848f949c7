"""Tests of mjinspect.digest: one canonical JSON text and one SHA-256 for every derived key."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from mjinspect.digest import canonical_json, digest, sha256_hex


@dataclass(frozen=True)
class Settings:
    steps: int
    rate: float
    sizes: tuple[int, ...]


@pytest.mark.parametrize(
    ("value", "text"),
    [
        ({"b": 1, "a": [1, 2]}, '{"a":[1,2],"b":1}'),
        ({"z": {"y": 1, "x": 2}}, '{"z":{"x":2,"y":1}}'),
        (Settings(steps=3, rate=0.5, sizes=(1, 2)), '{"rate":0.5,"sizes":[1,2],"steps":3}'),
        (np.array([1.5, 2.0]), "[1.5,2.0]"),
        (np.int64(7), "7"),
        ({"x": math.nan, "y": math.inf, "z": -math.inf}, '{"x":null,"y":"inf","z":"-inf"}'),
        ("é", '"\\u00e9"'),
    ],
)
def test_canonical_json_is_sorted_and_compact(value, text):
    assert canonical_json(value) == text
    json.loads(text)


@pytest.mark.parametrize(
    ("one", "other"),
    [
        ({"a": 1, "b": 2}, {"b": 2, "a": 1}),
        (Settings(steps=3, rate=0.5, sizes=(1, 2)), {"sizes": [1, 2], "steps": 3, "rate": 0.5}),
        (np.array([[1, 2], [3, 4]]), [[1, 2], [3, 4]]),
        ((np.float64(0.25), np.int32(2)), [0.25, 2]),
        ({"v": np.float32(math.nan)}, {"v": None}),
    ],
)
def test_equal_values_give_equal_text_and_digest(one, other):
    assert canonical_json(one) == canonical_json(other)
    assert digest(one) == digest(other)


def test_different_values_give_different_digests():
    values = [{"a": 1}, {"a": 2}, {"b": 1}, [1, 2], [2, 1], "1", 1, None]
    assert len({digest(v) for v in values}) == len(values)


def test_digest_is_the_sha256_of_the_canonical_text():
    value = {"env": "Hopper-v5", "seed": 0, "lr": 3e-4}
    text = canonical_json(value)
    assert digest(value) == hashlib.sha256(text.encode("utf-8")).hexdigest()
    assert digest(value) == digest(dict(reversed(list(value.items()))))


@pytest.mark.parametrize(
    ("data", "hexdigest"),
    [
        ("abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"),  # FIPS 180-2
        (b"abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"),
        ("", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"),
        ("é", hashlib.sha256("é".encode()).hexdigest()),
    ],
)
def test_sha256_hex(data, hexdigest):
    assert sha256_hex(data) == hexdigest
