"""Model files: size cap, byte-order mark, first byte, non-finite models, and the
checksum as an integrity check (not a signature)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import hexfeat
from hexfeat import LinearOvoSvm

MIB = 1024 * 1024


def fnv1a64(data: bytes) -> str:
    """The checksum as the format documents it, written from its definition."""
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) % 2**64
    return f"fnv1a64:{h:016x}"


def compact(model: dict) -> bytes:
    """The model's compact JSON. Python writes the numbers of these tests (0.5, 1e+300,
    1e-310) as the Rust writer does; not every float (1e-05 is 0.00001 there)."""
    return json.dumps(model, separators=(",", ":"), ensure_ascii=False).encode()


def small_model() -> LinearOvoSvm:
    native = hexfeat._native.LinearOvoSvm(
        ["a", "b", "c"],
        np.array([[1.0, 2.0], [0.5, -1.0], [3.0, 0.25]]),
        np.array([0.5, -1.5, 2.0]),
        np.array([1.0, -2.0]),
        np.array([2.0, 0.5]),
        feature_names=["x0", "x1"],
    )
    return LinearOvoSvm(native)


def write_with_checksum(path, doc):
    doc["checksum"] = fnv1a64(compact(doc["model"]))
    path.write_text(json.dumps(doc, indent=2))


def test_checksum_is_the_documented_fnv1a_of_the_compact_model():
    doc = json.loads(small_model().to_json())
    assert doc["checksum"] == fnv1a64(compact(doc["model"]))


def test_an_edit_with_a_recomputed_checksum_loads_by_design(tmp_path):
    # integrity check, not a signature
    doc = json.loads(small_model().to_json())
    doc["model"]["intercept"][0] = 7.5
    write_with_checksum(tmp_path / "m.json", doc)
    assert LinearOvoSvm.load(tmp_path / "m.json").intercept_[0] == 7.5


def _set(**fields):
    def edit(model):
        for key, value in fields.items():
            part, i, j = key.split("_")
            target = model["coef"][int(i)] if part == "coef" else model["scaler"][part]
            target[int(j)] = value

    return edit


@pytest.mark.parametrize(
    ("field", "edit"),
    [
        ("scaler.scale", _set(scale_0_0=1e-310)),  # subnormal: folds to ~1e310
        ("scaler.scale", _set(scale_0_1=0.0)),
        ("scaler.scale", _set(coef_0_0=1e300, scale_0_0=1e-10)),  # w / s overflows
        ("scaler.mean", _set(coef_0_0=3.0, scale_0_0=0.5, mean_0_0=1e308)),  # b - w'.m
    ],
)
def test_overflowing_models_are_refused_at_load_naming_the_field(tmp_path, field, edit):
    doc = json.loads(small_model().to_json())
    edit(doc["model"])
    path = tmp_path / "m.json"
    write_with_checksum(path, doc)
    with pytest.raises(hexfeat.ModelFormatError, match=field):
        LinearOvoSvm.load(path)


def test_a_byte_order_mark_is_skipped(tmp_path):
    model = small_model()
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + model.to_json().encode())
    assert LinearOvoSvm.load(path) == model
    assert LinearOvoSvm.from_json("\ufeff" + model.to_json()) == model


def test_a_file_over_the_cap_is_refused_before_reading(tmp_path):
    # a sparse 3 GiB file: reading it would take seconds and gigabytes
    path = tmp_path / "huge.json"
    with open(path, "wb") as f:
        f.truncate(3 * 1024 * MIB)
    with pytest.raises(hexfeat.ModelFormatError) as info:
        LinearOvoSvm.load(path)
    msg = str(info.value)
    assert "3221225472 bytes" in msg and "268435456 bytes (256.0 MiB)" in msg, msg
    assert "max_bytes" in msg


def test_the_cap_can_be_lowered_and_raised(tmp_path):
    model = small_model()
    path = tmp_path / "m.json"
    model.save(path)
    size = path.stat().st_size
    with pytest.raises(hexfeat.ModelFormatError, match=f"{size} bytes"):
        LinearOvoSvm.load(path, max_bytes=size - 1)
    assert LinearOvoSvm.load(path, max_bytes=size) == model
    for bad in (True, -1, "1000", 1.5e6, 2**70):
        with pytest.raises(hexfeat.InputError, match="max_bytes"):
            LinearOvoSvm.load(path, max_bytes=bad)


def test_a_large_non_json_file_is_refused_at_its_first_byte(tmp_path):
    path = tmp_path / "zeros.json"
    with open(path, "wb") as f:
        f.truncate(40 * MIB)
    with pytest.raises(hexfeat.ModelFormatError, match="byte 0x00"):
        LinearOvoSvm.load(path)
    path.write_bytes(b"  [1, 2]")
    with pytest.raises(hexfeat.ModelFormatError, match="not a JSON model file"):
        LinearOvoSvm.load(path)


def test_missing_file_and_bad_path():
    with pytest.raises(FileNotFoundError):
        LinearOvoSvm.load("/nonexistent/dir/m.json")
    with pytest.raises(hexfeat.InputError, match="path"):
        LinearOvoSvm.load(b"m.json")  # type: ignore[arg-type]


@pytest.mark.skipif(sys.platform != "linux", reason="RLIMIT_AS semantics")
def test_loading_needs_a_few_times_the_file_size_in_memory(tmp_path):
    # a ~30 MB model, loaded in a fresh interpreter whose address space is capped at
    # what it needs after import plus 8 times the file size
    classes = [f"c{i}" for i in range(10)]
    rng = np.random.default_rng(0)
    f = 40_000
    model = LinearOvoSvm(
        hexfeat._native.LinearOvoSvm(
            classes,
            rng.normal(size=(45, f)),
            rng.normal(size=45),
            feature_names=[f"x{i}" for i in range(f)],
        )
    )
    path = tmp_path / "big.json"
    model.save(path)
    size = path.stat().st_size
    assert size > 25 * MIB
    script = textwrap.dedent(
        f"""
        import resource, sys
        import numpy, hexfeat
        def vm():
            with open("/proc/self/status") as s:
                for line in s:
                    if line.startswith("VmSize:"):
                        return int(line.split()[1]) * 1024
        limit = vm() + 8 * {size}
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        m = hexfeat.LinearOvoSvm.load({str(path)!r})
        print(m.n_features_in_)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == [str(f)]
