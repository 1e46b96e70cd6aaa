"""CI check of the Rust example: write a model and a recording CSV, run the binary on
the CSV (as a path and on stdin), and compare its lines with hexfeat's Python stream.

    python3 examples/classify-csv/ci_check.py target/release/hexfeat-classify-csv
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import hexfeat
from hexfeat import synthetic
from hexfeat.io.recording import Recording, read_recording, write_recording


def main(binary: str) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        model_path = Path(tmp) / "terrain.json"
        csv_path = Path(tmp) / "walk.csv"
        logs, labels = synthetic.terrain_like_logs(n_per_class=1, seconds=25.0, seed=3)
        hexfeat.train(logs, labels).save(model_path)
        t, goal, actual = synthetic.servo_log(30.0, seed=4, load_ticks=6.0)
        servos = [f"s{i}" for i in range(6)]
        meta = {"robot": "ci", "servos": servos, "units": {"t": "s"}}
        write_recording(Recording(t, goal, actual, "grass", "ci", meta), csv_path)
        rec = read_recording(csv_path)
        stream = hexfeat.StreamingClassifier(hexfeat.LinearOvoSvm.load(model_path))
        results = stream.push(rec.t, rec.goal, rec.actual) + stream.finish()
        want = [
            f"{r.t_start:.3f} {r.t_end:.3f} "
            + (f"skipped {r.reason}: {r.message}" if r.skipped else str(r.label))
            for r in results
        ]
        by_path = subprocess.run(
            [binary, str(model_path), str(csv_path)], capture_output=True, text=True, check=True
        ).stdout.splitlines()
        by_stdin = subprocess.run(
            [binary, str(model_path), "-"],
            input=csv_path.read_text(),
            capture_output=True,
            text=True,
            check=True,
        ).stdout.splitlines()
    if by_path != want or by_stdin != want:
        print("classify-csv differs from hexfeat.StreamingClassifier:", file=sys.stderr)
        for a, b in zip(by_path, want, strict=False):
            if a != b:
                print(f"  rust:   {a}\n  python: {b}", file=sys.stderr)
        return 1
    print(f"classify-csv: {len(want)} windows, equal to hexfeat.StreamingClassifier")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
