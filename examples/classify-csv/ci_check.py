"""CI check of the Rust example.

1. Servo: write a model (the linear SVM, and an RBF SVM of another file format) and a
   recording CSV, run the binary on the CSV (as a path and on stdin), and compare its
   lines with hexfeat's Python stream.
2. Any sensor: fit naive Bayes (with and without a novelty score), linear and RBF SVMs
   and logistic regression on the BorealTC-mini windows (10 channels, 190 period
   features), export each, run the binary on runs' sensor CSVs (``imu=... pro=...``),
   and compare its labels with Python's predictions for the same windows
   (``model.predict(fs.transform(cut_windows(rec, 1.7, 1.7))[0])``); the same for the
   shipped model (naive Bayes on the ``transfer`` set, period features and the
   ``GravityAligned`` block, with its novelty score: ``hexfeat evaluate-borealtc
   --export``), and naive Bayes on the ``Demeaned`` and ``SpeedNormalised`` blocks:
   every block computed by the core, for Python's ``transform`` as for the example.
3. Per-gait: a ``GaitConditionedClassifier`` (naive Bayes, and the paper's RBF SVM)
   fitted on the BorealTC-mini windows with a gait code per run (two gaits of both
   terrains' runs and one gait of a single run, answered by a constant), exported as a
   ``PerGaitModel``; the binary with ``--gait CODE`` on each run against Python's
   ``model.predict(model.with_gait(X, CODE))``; an unknown gait code, a per-gait model
   without ``--gait`` and ``--gait`` with another model are one-line errors. A servo
   per-gait model (a linear SVM per gait) with ``--gait`` streams as Python's stream of
   that gait's own model.
4. Errors: an unknown model format, a recording without a channel the feature set
   needs, a kind the core does not know (an extractor registered in Python), the
   shipped model on an accelerometer reading zero (no gravity direction): exit status
   1 and a one-line message, no panic.

    python3 examples/classify-csv/ci_check.py target/release/hexfeat-classify-csv
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

import hexfeat
from hexfeat import synthetic
from hexfeat.evaluation.borealtc import (
    FEATURE_SETS,
    RATE_HZ,
    SHIPPED_FEATURES,
    borealtc_windows,
    default_feature_set,
    export_shipped_model,
    read_borealtc,
)
from hexfeat.evaluation.study import GaitConditionedClassifier, with_gait
from hexfeat.features.channels import Segments, cut_windows
from hexfeat.features.featureset import Extractor, FeatureSet, PeriodStats, register_extractor
from hexfeat.features.invariant import Demeaned, SpeedNormalised
from hexfeat.io.recording import Recording, read_recording, write_recording
from hexfeat.models.exported import export_sklearn

MINI = Path(__file__).resolve().parents[2] / "tests" / "data" / "borealtc-mini"


def _run(binary: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([binary, *args], capture_output=True, text=True, check=False)


def check_feature_set_models(binary: str) -> int:
    """Every exported model family on BorealTC-mini, the example against Python."""
    runs = read_borealtc(MINI)
    w = borealtc_windows(runs, default_feature_set())
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    families = {
        "naive Bayes": GaussianNB(),
        "linear SVM": make_pipeline(StandardScaler(), SVC(kernel="linear", C=0.1)),
        "RBF SVM": make_pipeline(StandardScaler(), SVC(kernel="rbf")),
        "logistic regression": make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000)),
    }
    failures = 0
    n_windows = 0
    with tempfile.TemporaryDirectory() as tmp:
        models = {}
        for name, est in families.items():
            models[name] = export_sklearn(
                est.fit(w.X, w.y), feature_names=w.names, feature_set=fs, metadata=meta
            )
        models["naive Bayes + novelty"] = hexfeat.with_novelty(
            models["naive Bayes"], w.X, w.y, w.groups
        )
        # the shipped model, as `hexfeat evaluate-borealtc --export` writes it
        wt = borealtc_windows(runs, FEATURE_SETS[SHIPPED_FEATURES]())
        shipped = "shipped (transfer) + novelty"
        models[shipped] = hexfeat.with_novelty(export_shipped_model(wt), wt.X, wt.y, wt.groups)
        kinds_of = [e.kind for e in hexfeat.FeatureSet.from_dict(wt.feature_set).extractors]
        assert "GravityAligned" in kinds_of, kinds_of
        # the other two transfer blocks, with period features
        transfer = FeatureSet(
            [
                PeriodStats(["imu.*"]),
                Demeaned(["pro.*"]),
                SpeedNormalised(["imu.a*"], speed=["pro.vel*"], floor_mps=0.1),
            ],
            rate_hz=RATE_HZ,
        )
        wd = borealtc_windows(runs, transfer)
        models["naive Bayes (Demeaned, SpeedNormalised)"] = export_sklearn(
            GaussianNB().fit(wd.X, wd.y),
            feature_names=wd.names,
            feature_set=FeatureSet.from_dict(wd.feature_set),
            metadata={"window_s": repr(wd.window_s), "hop_s": repr(wd.hop_s)},
        )
        n_shipped = 0
        for name, model in models.items():
            path = Path(tmp) / "model.json"
            model.save(path)
            fs = model.feature_set
            assert isinstance(fs, FeatureSet) and fs.rate_hz is not None
            for run in runs[::3]:
                files = {
                    s.name: MINI / run.terrain / f"{s.name}_{run.run}.csv"
                    for s in run.recording.sensors
                }
                seg = cut_windows(run.recording, w.window_s, w.hop_s, fs.rate_hz)
                X, _ = fs.transform(seg)
                if name.endswith("novelty"):
                    labels = model.predict_or_unknown(X)
                else:
                    labels = model.predict(X)
                want = [
                    f"{t:.3f} {t + w.window_s:.3f} {lab}"
                    for t, lab in zip(seg.start_times.tolist(), labels.tolist(), strict=True)
                ]
                got = _run(binary, str(path), *(f"{k}={v}" for k, v in files.items()))
                if got.returncode != 0 or got.stdout.splitlines() != want:
                    failures += 1
                    print(
                        f"classify-csv differs from Python ({name}, {run.group}):", file=sys.stderr
                    )
                    print(f"  stderr: {got.stderr.strip()}", file=sys.stderr)
                    for a, b in zip(got.stdout.splitlines(), want, strict=False):
                        if a != b:
                            print(f"  rust:   {a}\n  python: {b}", file=sys.stderr)
                n_windows += len(want)
                n_shipped += len(want) if name == shipped else 0
        kinds = sorted({type(m).__name__ for m in models.values()})
        print(
            f"classify-csv: {n_windows} BorealTC windows over {len(models)} models "
            f"({', '.join(kinds)}), equal to Python's predictions; of them {n_shipped} "
            f"windows of the shipped model ({' + '.join(kinds_of)}, novelty)"
            if not failures
            else f"classify-csv: {failures} runs differ"
        )
        failures += check_errors(binary, Path(tmp), runs, w, models["naive Bayes"], models[shipped])
    return failures


class FirstSample(Extractor):
    """An extractor of the user's (not one of hexfeat's kinds): each channel's first
    sample of the window, computed in Python."""

    kind = "FirstSample"

    def names(self, chans: list[str]) -> list[str]:
        return [f"{c}.first" for c in chans]

    def transform(self, seg: Segments, chans: list[str]) -> np.ndarray:
        idx = [seg.channels.index(c) for c in chans]
        return np.stack([seg.x[s, idx] for s in seg.starts.tolist()])


register_extractor(FirstSample)


def check_per_gait_models(binary: str) -> int:
    """Per-gait models on BorealTC-mini, the example (``--gait CODE``) against Python."""
    runs = read_borealtc(MINI)
    w = borealtc_windows(runs, default_feature_set())
    fs = hexfeat.FeatureSet.from_dict(w.feature_set)
    meta = {"window_s": repr(w.window_s), "hop_s": repr(w.hop_s)}
    # a gait per run: the first run of each terrain, the second (but SNOW's), SNOW/08 alone
    gait_of = {
        r.group: 0 if i % 2 == 0 else (2 if r.group == "SNOW/08" else 1) for i, r in enumerate(runs)
    }
    Xg, _ = with_gait(w.X, [gait_of[g] for g in w.groups])
    failures = n_windows = 0
    families = {
        "naive Bayes": GaussianNB(),
        "RBF SVM": make_pipeline(StandardScaler(), SVC(kernel="rbf", gamma="auto")),
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "per_gait.json"
        for name, est in families.items():
            clf = GaitConditionedClassifier(est).fit(Xg, w.y)
            model = clf.to_rust(w.names, fs, metadata=meta)
            assert model.constant == {2.0: "SNOW"}, model.constant
            model.save(path)
            for run in runs:
                code = gait_of[run.group]
                files = {
                    s.name: MINI / run.terrain / f"{s.name}_{run.run}.csv"
                    for s in run.recording.sensors
                }
                seg = cut_windows(run.recording, w.window_s, w.hop_s, fs.rate_hz)
                X, _ = fs.transform(seg)
                labels = model.predict(model.with_gait(X, code))
                np.testing.assert_array_equal(
                    labels, clf.predict(np.column_stack([X, np.full(len(X), float(code))]))
                )
                want = [
                    f"{t:.3f} {t + w.window_s:.3f} {lab}"
                    for t, lab in zip(seg.start_times.tolist(), labels.tolist(), strict=True)
                ]
                args = ["--gait", str(code), str(path), *(f"{k}={v}" for k, v in files.items())]
                got = _run(binary, *args)
                if got.returncode != 0 or got.stdout.splitlines() != want:
                    failures += 1
                    print(
                        f"classify-csv differs from Python (per-gait {name}, {run.group}, "
                        f"gait {code}): {got.stderr.strip()}",
                        file=sys.stderr,
                    )
                n_windows += len(want)
        run = runs[0]
        sensors = [f"{s}={MINI / run.terrain / f'{s}_{run.run}.csv'}" for s in ("imu", "pro")]
        other = Path(tmp) / "nb.json"
        export_sklearn(GaussianNB().fit(w.X, w.y), w.names, fs, metadata=meta).save(other)
        cases = [
            ("an unknown gait code", ["--gait", "9", str(path), *sensors], "--gait: 9 is not"),
            ("no --gait", [str(path), *sensors], "--gait: a per-gait model needs"),
            ("--gait with another model", ["--gait", "1", str(other), *sensors], "only a per-gait"),
        ]
        for what, args, needle in cases:
            got = _run(binary, *args)
            lines = got.stderr.strip().splitlines()
            if (
                got.returncode != 1
                or len(lines) != 1
                or needle not in lines[0]
                or "panic" in got.stderr
            ):
                failures += 1
                print(
                    f"classify-csv, {what}: status {got.returncode}, stderr {got.stderr!r}",
                    file=sys.stderr,
                )
        bad = _run(binary, "--gait", "walk", str(path), *sensors)
        if bad.returncode != 2 or "--gait: expected a number" not in bad.stderr:
            failures += 1
            print(
                f"classify-csv, --gait walk: status {bad.returncode}, {bad.stderr!r}",
                file=sys.stderr,
            )
    print(
        f"classify-csv: {n_windows} BorealTC windows of per-gait models ({', '.join(families)}; "
        f"three gaits, one a constant) with --gait, equal to Python's; {len(cases) + 1} "
        "bad gait arguments refused"
        if not failures
        else f"classify-csv: per-gait, {failures} failures"
    )
    return failures


def check_errors(binary: str, tmp: Path, runs, w, model, shipped) -> int:
    """Clear one-line errors with exit status 1, never a panic."""
    run = runs[0]
    imu = f"imu={MINI / run.terrain / f'imu_{run.run}.csv'}"
    pro = f"pro={MINI / run.terrain / f'pro_{run.run}.csv'}"
    good = tmp / "good.json"
    model.save(good)
    unknown = tmp / "forest.json"
    unknown.write_text(good.read_text().replace("hexfeat-gaussian-nb", "hexfeat-forest", 1))
    # a kind the core does not know (an extractor registered in Python): refused
    custom = FeatureSet([PeriodStats(["imu.*"]), FirstSample(["pro.*"])], rate_hz=RATE_HZ)
    segs = [cut_windows(r.recording, w.window_s, w.hop_s, RATE_HZ) for r in runs[:4]]
    X, names = custom.transform(segs)
    y = np.concatenate([[r.terrain] * len(s) for r, s in zip(runs[:4], segs, strict=True)])
    python_only = export_sklearn(
        GaussianNB().fit(X, y),
        feature_names=names,
        feature_set=custom,
        metadata={"window_s": "1.7", "hop_s": "1.7"},
    )
    python_only_path = tmp / "custom.json"
    python_only.save(python_only_path)
    # an accelerometer reading zero: the gravity-aligned block has no gravity direction
    shipped_path = tmp / "shipped.json"
    shipped.save(shipped_path)
    lines = (MINI / run.terrain / f"imu_{run.run}.csv").read_text().splitlines()
    header = lines[0].split(",")
    acc = [header.index(c) for c in ("ax", "ay", "az")]
    rows = [r.split(",") for r in lines[1:]]
    for r in rows:
        for j in acc:
            r[j] = "0.0"
    no_gravity = tmp / "imu_no_gravity.csv"
    no_gravity.write_text("\n".join([lines[0], *(",".join(r) for r in rows)]) + "\n")
    cases = [
        ("unknown format", [str(unknown), imu, pro], "hexfeat-forest"),
        ("missing channels", [str(good), imu], 'pattern "pro.*" matches no channel'),
        ("an unknown kind", [str(python_only_path), imu, pro], 'unknown kind "FirstSample"'),
        ("no gravity direction", [str(shipped_path), f"imu={no_gravity}", pro], "no gravity"),
        ("a malformed argument", [str(good), "imu_02.csv", pro], "NAME=FILE.csv"),
    ]
    failures = 0
    for what, args, needle in cases:
        got = _run(binary, *args)
        lines = got.stderr.strip().splitlines()
        if (
            got.returncode != 1
            or len(lines) != 1
            or needle not in lines[0]
            or "panic" in got.stderr
        ):
            failures += 1
            print(
                f"classify-csv, {what}: status {got.returncode}, stderr {got.stderr!r}",
                file=sys.stderr,
            )
    if not failures:
        print(f"classify-csv: {len(cases)} bad inputs refused with one-line errors")
    return failures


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
    failures = check_servo_kernel_model(binary, logs, labels, rec)
    failures += check_feature_set_models(binary)
    return 1 if failures + check_per_gait_models(binary) else 0


def check_servo_kernel_model(binary: str, logs, labels, rec: Recording) -> int:
    """A servo model of another format (an RBF SVM on the 660 features) streams as
    Python's stream of the same file."""
    config = hexfeat.FeatureConfig()
    feats = [hexfeat.recording_features(t, g, a)[0] for t, g, a in logs]
    X = np.vstack(feats)
    y = np.concatenate([[lab] * len(f) for f, lab in zip(feats, labels, strict=True)])
    est = make_pipeline(StandardScaler(), SVC(kernel="rbf")).fit(X, y)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "kernel.json"
        csv_path = Path(tmp) / "walk.csv"
        write_recording(rec, csv_path)
        export_sklearn(est, feature_names=config.feature_names(), feature_set=config).save(path)
        stream = hexfeat.StreamingClassifier(hexfeat.load_model(path))
        back = read_recording(csv_path)
        results = stream.push(back.t, back.goal, back.actual) + stream.finish()
        want = [
            f"{r.t_start:.3f} {r.t_end:.3f} "
            + (f"skipped {r.reason}: {r.message}" if r.skipped else str(r.label))
            for r in results
        ]
        got = _run(binary, str(path), str(csv_path))
    if got.returncode != 0 or got.stdout.splitlines() != want:
        print(f"classify-csv (RBF servo model) differs: {got.stderr.strip()}", file=sys.stderr)
        return 1
    print(f"classify-csv: {len(want)} windows of an RBF SVM servo model, equal to the stream")
    return check_servo_per_gait_model(binary, X, y, rec)


def check_servo_per_gait_model(binary: str, X, y, rec: Recording) -> int:
    """A servo per-gait model (two gaits of alternate windows, a linear SVM each) with
    ``--gait CODE`` streams as Python's stream of that gait's own model (every window
    goes to it; without smoothing the label is its prediction)."""
    config = hexfeat.FeatureConfig()
    Xg, _ = with_gait(X, [i % 2 for i in range(len(X))])
    clf = GaitConditionedClassifier(make_pipeline(StandardScaler(), SVC(kernel="linear")))
    model = clf.fit(Xg, y).to_rust(config.feature_names(), config)
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "per_gait.json"
        csv_path = Path(tmp) / "walk.csv"
        write_recording(rec, csv_path)
        model.save(path)
        back = read_recording(csv_path)
        for code in (0, 1):
            stream = hexfeat.StreamingClassifier(model.models[float(code)])
            results = stream.push(back.t, back.goal, back.actual) + stream.finish()
            want = [
                f"{r.t_start:.3f} {r.t_end:.3f} "
                + (f"skipped {r.reason}: {r.message}" if r.skipped else str(r.label))
                for r in results
            ]
            got = _run(binary, "--gait", str(code), str(path), str(csv_path))
            if got.returncode != 0 or got.stdout.splitlines() != want:
                failures += 1
                print(
                    f"classify-csv (servo per-gait, gait {code}) differs: {got.stderr.strip()}",
                    file=sys.stderr,
                )
    if not failures:
        print(f"classify-csv: {len(want)} windows x 2 gaits of a servo per-gait model, equal")
    return failures


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
