"""The speed targets' table of the results page: per target its figure in this run, met
or not, and what stands between it and the floor.

Each target is computed from the run's benchmarks (``extra_info["case"]`` and
``["impl"]``, see ``bench_meta.py``); the window's gap is read off the floor table's
criterion medians of the same run (``floor.py``): its stages' times beside their floors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import floor  # benches/floor.py

WINDOW = "window_features: one window, ~62 raw samples x 6 servos -> 660 features"
STEP = "StreamingClassifier.push: one step per emitted window, features + prediction"
SAMPLE = "StreamingClassifier.push: amortised per pushed sample (10-min log, chunks of 100)"
CORES = "recording_features: 2 cores against the same call pinned to 1 CPU"
PREDICT = "LinearOvoSvm.predict: 1 vector (660 features, 5 classes)"
PERIOD = "period_features: one channel-period, 50 samples -> 19 features"
LEVEL = "level_body: one stance of 6 feet"
RBF_ONE = "RBF SVM predict: one vector of 190 features, 5 classes"
RBF_BATCH = "RBF SVM predict: 10 000 vectors of 190 features, 5 classes"
# benches/test_bench_boosting.py: proba_and_novelty (hexfeat) against predict (baseline)
PROBA_NB = "naive Bayes proba_and_novelty against predict: one vector of 304 features, 5 classes"
PROBA_TREES = (
    "boosted trees proba_and_novelty against predict: one vector of 304 features, 5 classes"
)
TREES_ONE = "boosted trees predict: one vector of 304 features, 5 classes"
# benches/test_bench_fused_stream.py: the fused stream (hexfeat) against today's (baseline)
FUSED_STREAM = (
    "fused stream (Bayes filter + novelty + unknown) against today's stream: {what}, per window"
)
FUSED_WHAT = {
    "BorealTC-mini": "BorealTC-mini, 10 runs in 0.1-s ticks",
    "servo walk": "60-s servo walk in 7-sample chunks",
}
# benches/test_bench_channel_stream.py: a BorealTC run pushed every tick against offline
STREAM_TICK = (
    "StreamingClassifier.push_many: BorealTC run, {tick}-s ticks of every sensor, "
    "per window incl. predict, against offline"
)

Cases = dict[str, dict[str, dict[str, Any]]]


def _median(cases: Cases, case: str, impl: str) -> float | None:
    b = cases.get(case, {}).get(impl)
    return None if b is None else float(b["stats"]["median"])


def _us(seconds: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds / 1e-9:.3g} ns"


@dataclass(frozen=True)
class Target:
    text: str
    # (figure shown, met) from the run's cases; None when a case did not run
    measure: Callable[[Cases], tuple[str, bool] | None]
    between: str  # what stands between the target and the floor (the window's: computed)


def _ratio(case: str, impl: str, at_least: float) -> Callable[[Cases], tuple[str, bool] | None]:
    def measure(cases: Cases) -> tuple[str, bool] | None:
        hx, other = _median(cases, case, "hexfeat"), _median(cases, case, impl)
        if hx is None or other is None:
            return None
        r = other / hx
        return f"{_us(hx)} against {_us(other)}: {r:.3g}×", r >= at_least

    return measure


def _at_most_times(case: str, impl: str, times: float):  # type: ignore[no-untyped-def]
    """hexfeat's median at most ``times`` that of ``impl`` in the same case."""

    def measure(cases: Cases) -> tuple[str, bool] | None:
        hx, other = _median(cases, case, "hexfeat"), _median(cases, case, impl)
        if hx is None or other is None:
            return None
        r = hx / other
        return f"{_us(hx)} against {_us(other)}: {r:.3g}×", r <= times

    return measure


def _at_most(case: str, seconds: float, per_item: bool = False):  # type: ignore[no-untyped-def]
    def measure(cases: Cases) -> tuple[str, bool] | None:
        b = cases.get(case, {}).get("hexfeat")
        if b is None:
            return None
        t = float(b["stats"]["median"])
        if per_item:
            t /= b["extra_info"].get("items", 1)
        return _us(t), t <= seconds

    return measure


def _step(cases: Cases) -> tuple[str, bool] | None:
    step, window = _median(cases, STEP, "hexfeat"), _median(cases, WINDOW, "hexfeat")
    if step is None or window is None:
        return None
    r = step / window
    return f"{_us(step)} a step against {_us(window)} a window: {r:.3g}×", r <= 1.1


TARGETS = (
    Target(
        "one servo window ≥ 100× the vectorised NumPy reference",
        _ratio(WINDOW, "baseline", 100.0),
        "",
    ),
    Target(
        "one servo window ≥ 300× the plain-Python loop reference",
        _ratio(WINDOW, "loop reference", 300.0),
        "",
    ),
    Target(
        "stream per emitted window ≤ 1.1× one window",
        _step,
        "the step adds the prediction (the floor table's decisions and votes) and the "
        "result object to the window",
    ),
    Target(
        "≤ 60 ns per pushed sample",
        _at_most(SAMPLE, 60e-9, per_item=True),
        "the ring-buffer copy and the order checks of every chunk",
    ),
    Target(
        "`recording_features` on 2 cores ≥ 1.8× its one-CPU rate",
        _ratio(CORES, "baseline", 1.8),
        "the windows are independent (rayon over windows); what is left is the serial "
        "part: the pieces of the whole log and the result array",
    ),
    Target(
        "one-vector `predict` through Python ≤ 2 µs",
        _at_most(PREDICT, 2e-6),
        "the core's decisions (the floor table's whole prediction, 52.8 kB of weights "
        "from L2) and the call: the argument's borrow, the one-label array",
    ),
    Target(
        "one `period_features` period through Python ≤ 2 µs",
        _at_most(PERIOD, 2e-6),
        "the core's arithmetic on 50 samples (two real FFTs of 50, the median selection); "
        "the call and the result array",
    ),
    Target(
        "one `level_body` through Python ≤ 2 µs",
        _at_most(LEVEL, 2e-6),
        "four NumPy result arrays and the tuple, made per call around a 6-point QR",
    ),
    Target(
        "RBF `KernelOvoSvm` ≥ 10× scikit-learn on one vector",
        _ratio(RBF_ONE, "baseline", 10.0),
        "the squared distances (3 flops a feature and support vector), one `exp` per "
        "support vector",
    ),
    Target(
        "RBF `KernelOvoSvm` ≥ 5× scikit-learn on 10 000",
        _ratio(RBF_BATCH, "baseline", 5.0),
        "the squared distances and one `exp` per support vector",
    ),
    Target(
        "naive Bayes probabilities + novelty score ≤ 2× `predict` (one vector)",
        _at_most_times(PROBA_NB, "baseline", 2.0),
        "a second naive Bayes (the novelty score's) over the same row, and two result arrays",
    ),
    Target(
        "boosted trees probabilities + novelty score ≤ 2× `predict` (one vector)",
        _at_most_times(PROBA_TREES, "baseline", 2.0),
        "the novelty score's naive Bayes over the row beside the trees, two result arrays",
    ),
    *(
        Target(
            f"a BorealTC run streamed in {tick}-s ticks (`push_many`) ≤ 1.2× offline",
            _at_most_times(STREAM_TICK.format(tick=tick), "baseline", 1.2),
            "one Python call per tick (about 1.2 µs each, 17 a window at 0.1 s) and the "
            "stream's construction (about 0.2 ms) beside offline's one batch over both cores",
        )
        for tick in ("0.1", "0.5", "1.7")
    ),
    *(
        Target(
            f"fused stream (Bayes filter, novelty, unknown) ≤ 1.1× today's stream ({name})",
            _at_most_times(FUSED_STREAM.format(what=what), "baseline", 1.1),
            "per window a novelty score (a naive Bayes over the window's features) and a "
            "filter update over the classes, beside the window's features and prediction",
        )
        for name, what in FUSED_WHAT.items()
    ),
    Target(
        "boosted trees `predict` faster than scikit-learn (one vector)",
        _ratio(TREES_ONE, "baseline", 1.0),
        "",
    ),
)


def window_gap(medians: dict[str, float]) -> str:
    """The window's stages against their floors, largest excess first, and the time the
    stage benchmarks do not account for."""
    r = floor.rates(medians)
    whole = medians.get("window_into cycled over 32 windows (660 features)")
    if r is None or whole is None:
        return "the floor table did not run"
    parts = []
    total = 0.0
    for st in floor.stages():
        if st.name not in floor.WINDOW_STAGES or st.bench not in medians:
            continue
        t, fl = medians[st.bench], floor.floor_ns(st, r)
        total += t
        parts.append((t - fl, f"{st.name} {floor.fmt_ns(t)} ({t / fl:.3g}× its floor)"))
    parts.sort(reverse=True)
    shown = "; ".join(p for _, p in parts[:4])
    return (
        f"criterion's `window_into` {floor.fmt_ns(whole)}: {shown}; "
        f"{floor.fmt_ns(max(whole - total, 0.0))} not attributed to a stage"
    )


def section(benchmarks: list[dict[str, Any]], medians: dict[str, float]) -> str:
    cases: Cases = {}
    for b in benchmarks:
        info = b["extra_info"]
        cases.setdefault(info["case"], {})[info["impl"]] = b
    lines = [
        "## The speed targets",
        "",
        "Each target's figure from this run, beside its reference; what stands between "
        "it and the floor where it is not met (for the window from the floor table below).",
        "",
        "| target | figure (this run) | met? | between it and the floor |",
        "|---|---|---|---|",
    ]
    gap = window_gap(medians)
    for t in TARGETS:
        m = t.measure(cases)
        between = t.between or gap
        if m is None:
            lines.append(f"| {t.text} | not in this run | not measured | {between} |")
            continue
        figure, ok = m
        shown = "" if ok else between
        lines.append(f"| {t.text} | {figure} | {'yes' if ok else '**no**'} | {shown} |")
    return "\n".join(lines)
