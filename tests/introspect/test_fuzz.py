"""A mutation fuzzer for `describe`: malformed MJCF documents and kwarg strings.

Every input must end in a parsed model (exit 0) or one `error:` line with exit code 2 — no
traceback, no hang, no crash of the interpreter. The seed is fixed (`DEFAULT_SEED`), so a run of the
suite is repeatable; set MJINSPECT_FUZZ_SEED to explore others (e.g. ``MJINSPECT_FUZZ_SEED=$RANDOM``).
It is printed so a failure can be reproduced.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path

from conftest import KITCHEN_SINK

HERE = Path(__file__).resolve().parents[1]
N_DOCS = 800
N_KWARGS = 250

FOREIGN = """<mujoco model="f"><compiler angle="radian" autolimits="true"/>
<default><default class="a"><geom rgba="1 0 0 1"/><default class="b"><joint damping="2"/></default></default></default>
<asset><hfield name="h" nrow="2" ncol="2" elevation="0 1 1 0" size="1 1 0.1 0.1"/>
<mesh name="tet" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
<worldbody><geom type="hfield" hfield="h"/>
<replicate count="3" offset="0.3 0 0"><body pos="0 0 1" childclass="b"><joint type="ball"/><geom type="mesh" mesh="tet"/>
<site name="s"/></body></replicate>
<body name="free"><freejoint/><geom type="ellipsoid" size="0.1 0.2 0.3"/></body></worldbody>
<keyframe><key name="k" time="1"/></keyframe>
<sensor><accelerometer site="s0"/><clock/></sensor></mujoco>"""

SEEDS = [KITCHEN_SINK, FOREIGN]
JUNK = [
    "",
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "999999",
    "abc",
    "0 0",
    "1 2 3 4 5 6 7 8 9 10 11",
    "&amp;",
    "&lt;x&gt;",
    "true",
    "-0",
    "1e-320",
    "0x10",
    "..",
    "world",
    "\u00e9\u4e2d",
    "12 nan 3",
]
TAGS = [
    "body",
    "geom",
    "joint",
    "site",
    "replicate",
    "include",
    "default",
    "tendon",
    "spatial",
    "fixed",
    "actuator",
    "motor",
    "sensor",
    "equality",
    "weld",
    "mesh",
    "hfield",
    "frame",
    "freejoint",
    "camera",
]
ATTRS = [
    "name",
    "size",
    "pos",
    "type",
    "count",
    "offset",
    "file",
    "class",
    "joint",
    "range",
    "gear",
    "fromto",
    "mesh",
    "site",
    "body1",
    "euler",
    "quat",
    "mass",
    "ctrlrange",
    "axis",
]


def mutate(doc: str, rng: random.Random) -> str:
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(7)
        n = len(doc)
        a, b = sorted(rng.randrange(n + 1) for _ in range(2))
        if op == 0:
            doc = doc[:a] + doc[b:]  # delete a span
        elif op == 1:
            doc = doc[:a] + doc[a:b] + doc[a:]  # duplicate a span
        elif op == 2:  # replace an attribute value
            quotes = [i for i, c in enumerate(doc) if c == '"']
            if len(quotes) >= 2:
                k = rng.randrange(len(quotes) - 1)
                doc = doc[: quotes[k] + 1] + rng.choice(JUNK) + doc[quotes[k + 1] :]
        elif op == 3:  # insert an element with random attributes
            attrs = " ".join(
                f'{rng.choice(ATTRS)}="{rng.choice(JUNK)}"' for _ in range(rng.randint(0, 3))
            )
            tag = rng.choice(TAGS)
            doc = (
                doc[:a]
                + (f"<{tag} {attrs}/>" if rng.random() < 0.7 else f"<{tag} {attrs}>")
                + doc[a:]
            )
        elif op == 4:
            doc = doc[:a]  # truncate
        elif op == 5:  # rename a tag
            tag = rng.choice(TAGS)
            doc = doc.replace(f"<{tag}", f"<{rng.choice(TAGS)}", 1)
        else:  # flip a character
            if n:
                i = rng.randrange(n)
                doc = doc[:i] + chr(rng.randrange(32, 127)) + doc[i + 1 :]
    return doc


KW_NAMES = [
    "frame_skip",
    "reset_noise_scale",
    "xml_file",
    "default_camera_config",
    "width",
    "render_mode",
    "nonexistent",
    "frame-skip",
    "",
    "1abc",
    "camera_id",
    "max_geom",
]
KW_VALUES = [
    "1",
    "0",
    "-5",
    "1e999",
    "nan",
    "(1,",
    "[[",
    "'x'",
    "True",
    "None",
    "{'a': 1}",
    "lambda: 0",
    "__import__('os')",
    "/etc/passwd",
    "inverted_pendulum.xml",
    "2.5",
    "(1, 2)",
    "''",
    "10**10",
    "✓",
]


DEFAULT_SEED = 20261216


def inputs(seed: int, tmp: Path) -> list[list[str]]:
    rng = random.Random(seed)
    out = []
    for i in range(N_DOCS):
        path = tmp / f"doc{i}.xml"
        path.write_text(mutate(rng.choice(SEEDS), rng), encoding="utf-8", errors="surrogatepass")
        out.append(
            [
                "describe",
                str(path),
                "--model-only",
                "-f",
                rng.choice(["json", "markdown", "rich"]),
                "--compile-timeout",
                "3",
            ]
        )
    for _ in range(N_KWARGS):
        kws = []
        for _ in range(rng.randint(1, 2)):
            kws += [
                "--kw",
                f"{rng.choice(KW_NAMES)}={rng.choice(KW_VALUES)}"
                if rng.random() < 0.9
                else rng.choice(KW_VALUES),
            ]
        out.append(["describe", "InvertedPendulum-v5", "--model-only", "-f", "json", *kws])
    return out


def test_describe_survives_mutated_mjcf_and_kwargs(tmp_path):
    seed = int(os.environ.get("MJINSPECT_FUZZ_SEED", DEFAULT_SEED))
    print(f"fuzz seed {seed} (replay: MJINSPECT_FUZZ_SEED={seed})")
    cases = inputs(seed, tmp_path)
    assert len(cases) >= 1000
    proc = subprocess.run(
        [sys.executable, str(HERE / "fuzz_worker.py")],
        input="".join(json.dumps({"args": c}) + "\n" for c in cases),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
        cwd=HERE,
    )
    lines = [json.loads(line) for line in proc.stdout.splitlines()]
    results = [r for r in lines if "exit" in r]
    started = [r["start"] for r in lines if "start" in r]
    if proc.returncode != 0:
        last = started[-1] if started else None
        raise AssertionError(
            f"worker died ({proc.returncode}) on input {last}: {cases[last] if last is not None else ''}"
            f"\nseed {seed}\n{proc.stderr[-2000:]}"
        )
    assert len(results) == len(cases)
    outcomes = {0: 0, 2: 0}
    for r in results:
        case = cases[r["i"]]
        assert r["exception"] is None, (seed, case, r["exception"])
        assert r["exit"] in (0, 2), (seed, case, r)
        if r["exit"] == 2:
            err = [line for line in r["stderr"].splitlines() if line.strip()]
            assert len(err) == 1 and err[0].startswith("error: "), (seed, case, r["stderr"])
            assert "Traceback" not in r["stderr"]
        outcomes[r["exit"]] += 1
        assert r["seconds"] < 60, (seed, case, r["seconds"])
    print(f"outcomes: {outcomes}")
    # the fuzzer must reach both outcomes, or it tests nothing
    assert outcomes[0] > 20 and outcomes[2] > 200, outcomes
