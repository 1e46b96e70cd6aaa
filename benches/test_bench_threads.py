"""Several Python threads extracting or classifying at once: throughput with 1 and 2
threads on 2 cores, reported as a ratio (``extra_info["speedup_2_over_1"]``).

Each case does a fixed amount of work (the same for 1 and 2 threads), split evenly
over the threads; a ratio near 2 means the Rust work runs without the GIL in parallel,
near 1 that the threads take turns. Cases:

1. ``StreamingClassifier.push`` of 512-row chunks (one stream per thread);
2. ``StreamingClassifier.push`` of 18-row chunks (one window per push);
3. ``window_features`` of one window per call;
4. ``LinearOvoSvm.predict`` of 1000-row blocks.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from bench_meta import tag

import hexfeat

CASE = "threads: 2 Python threads vs 1 on 2 cores (throughput ratio)"


def _run_threads(n_threads, job, n_items):
    per = n_items // n_threads
    barrier = threading.Barrier(n_threads + 1)

    def worker(k):
        barrier.wait()
        job(k, per)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(n_threads)]
    for th in threads:
        th.start()
    barrier.wait()
    t0 = time.perf_counter()
    for th in threads:
        th.join()
    return time.perf_counter() - t0


def _measure(benchmark, name, job, n_items, unit):
    _run_threads(1, job, n_items)  # warm up
    one = min(_run_threads(1, job, n_items) for _ in range(3))
    two = min(_run_threads(2, job, n_items) for _ in range(3))
    tag(benchmark, CASE, "hexfeat", items=n_items, unit=unit, label=name)
    benchmark.extra_info["seconds_1_thread"] = one
    benchmark.extra_info["seconds_2_threads"] = two
    benchmark.extra_info["speedup_2_over_1"] = one / two
    benchmark.pedantic(_run_threads, args=(2, job, n_items), rounds=3, iterations=1)
    print(f"\n{name}: 1 thread {one:.3f} s, 2 threads {two:.3f} s, speedup {one / two:.2f}")


@pytest.fixture(scope="module")
def logs():
    return [hexfeat.synthetic.servo_log(300.0, seed=40 + k) for k in range(2)]


def _stream_job(model, logs, chunk):
    def job(k, per):
        t, goal, actual = logs[k % len(logs)]
        stream = hexfeat.StreamingClassifier(model)
        done = 0
        while done < per:
            stream.reset()
            for i in range(0, len(t), chunk):
                stream.push(t[i : i + chunk], goal[i : i + chunk], actual[i : i + chunk])
            done += 1

    return job


@pytest.mark.benchmark(group="threads")
def test_threads_streaming_512_rows(benchmark, svm_setup, logs):
    _measure(
        benchmark,
        "StreamingClassifier.push, 512-row chunks",
        _stream_job(svm_setup.model, logs, 512),
        4,
        "recording",
    )


@pytest.mark.benchmark(group="threads")
def test_threads_streaming_18_rows(benchmark, svm_setup, logs):
    _measure(
        benchmark,
        "StreamingClassifier.push, 18-row chunks",
        _stream_job(svm_setup.model, logs, 18),
        4,
        "recording",
    )


@pytest.mark.benchmark(group="threads")
def test_threads_window_features(benchmark, window_slices, config):
    def job(k, per):
        for i in range(per):
            t, goal, actual, start = window_slices[i % len(window_slices)]
            hexfeat.window_features(t, goal, actual, start, config)

    _measure(benchmark, "window_features, one window per call", job, 4000, "window")


@pytest.mark.benchmark(group="threads")
def test_threads_predict_blocks(benchmark, svm_setup):
    X = svm_setup.X
    model = svm_setup.model

    def job(k, per):
        for i in range(per):
            lo = (i * 1000) % (len(X) - 1000)
            model.predict(np.ascontiguousarray(X[lo : lo + 1000]))

    _measure(benchmark, "LinearOvoSvm.predict, 1000-row blocks", job, 200, "block")
