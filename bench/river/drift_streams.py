"""River learners on the drift streams written by `cargo bench --bench drift_streams`.

Reads <dir>/streams.csv and each stream's observations and query points, feeds
ARFClassifier, HoeffdingAdaptiveTreeClassifier and KNNClassifier (5 neighbours,
windows of 200 and 1000) test-then-train, measures the error on the query
points every 100 observations exactly as the Rust side does, then summarises
every learner (River and Rust, from curves_rust.csv) with one set of metric
definitions and prints a Markdown table (also written to <dir>/results.md).

Usage: python drift_streams.py DIR [--seed S]
"""

import csv
import sys
import time
from pathlib import Path

from river import forest, neighbors, tree

EVAL_EVERY = 100
RECOVERED_WITHIN = 0.05


def learners(seed):
    return {
        "ARF": lambda: forest.ARFClassifier(seed=seed),
        "HAT": lambda: tree.HoeffdingAdaptiveTreeClassifier(seed=seed),
        "KNN w=200": lambda: neighbors.KNNClassifier(
            n_neighbors=5, engine=neighbors.LazySearch(window_size=200)
        ),
        "KNN w=1000": lambda: neighbors.KNNClassifier(
            n_neighbors=5, engine=neighbors.LazySearch(window_size=1000)
        ),
    }


def read_rows(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        return header, [row for row in reader]


def load_stream(directory, name, dims):
    _, rows = read_rows(directory / f"{name}_stream.csv")
    stream = [
        ({f"x{d}": float(r[d]) for d in range(dims)}, r[dims] == "1", int(r[dims + 1]))
        for r in rows
    ]
    _, rows = read_rows(directory / f"{name}_queries.csv")
    queries = [{f"x{d}": float(r[d]) for d in range(dims)} for r in rows]
    truth = [[r[dims] == "1" for r in rows], [r[dims + 1] == "1" for r in rows]]
    return stream, queries, truth


def predict(model, x):
    # Before it has seen both classes a River model may answer None: infeasible,
    # as DARLING answers before its first tree.
    return model.predict_one(x) is True


def run(model, stream, queries, truth):
    curve, busy = [], 0.0
    for i, (x, y, phase) in enumerate(stream):
        start = time.perf_counter()
        predict(model, x)
        model.learn_one(x, y)
        busy += time.perf_counter() - start
        if (i + 1) % EVAL_EVERY == 0:
            wrong = sum(predict(model, q) != t for q, t in zip(queries, truth[phase]))
            curve.append((i + 1, wrong / len(queries), None))
    return curve, len(stream) / busy


def summarise(curve, change_at):
    """Mean and end error; after a change the peak and the observations until
    the error is back within RECOVERED_WITHIN of its value just before it."""
    errors = [e for _, e, _ in curve]
    out = {"mean": sum(errors) / len(errors), "end": errors[-1], "peak": None, "recover": None}
    if change_at is not None:
        before = [e for obs, e, _ in curve if obs <= change_at][-1]
        after = [(obs, e) for obs, e, _ in curve if obs > change_at]
        out["peak"] = max(e for _, e in after)
        out["recover"] = next(
            (obs - change_at for obs, e in after if e <= before + RECOVERED_WITHIN), "never"
        )
    return out


def main():
    directory = Path(sys.argv[1])
    seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 0
    _, meta = read_rows(directory / "streams.csv")
    rust_curves, rust_rates = {}, {}
    _, rows = read_rows(directory / "curves_rust.csv")
    for s, learner, obs, err, store in rows:
        rust_curves.setdefault((s, learner), []).append((int(obs), float(err), int(store)))
    _, rows = read_rows(directory / "throughput_rust.csv")
    for s, learner, rate in rows:
        rust_rates[(s, learner)] = float(rate)

    results = []
    with open(directory / "curves_river.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["stream", "learner", "obs", "error"])
        for name, dims, n, change_at in meta:
            change_at = int(change_at) if change_at else None
            stream, queries, truth = load_stream(directory, name, int(dims))
            for label in ("paper", "improved"):
                curve = rust_curves[(name, label)]
                store = f"{max(p[2] for p in curve)} / {curve[-1][2]}"
                results.append((name, f"DARLING {label}", summarise(curve, change_at),
                                store, rust_rates[(name, label)]))
            for label, make in learners(seed).items():
                curve, rate = run(make(), stream, queries, truth)
                out.writerows((name, label, obs, err) for obs, err, _ in curve)
                results.append((name, label, summarise(curve, change_at), "", rate))
                print(f"{name:<15} {label:<11} mean {results[-1][2]['mean']:.4f} "
                      f"{rate:9.0f} obs/s", file=sys.stderr, flush=True)
    table = render(results)
    (directory / "results.md").write_text(table)
    print(table)


def fmt(v, spec=".3f"):
    if v is None:
        return "—"
    return format(v, spec) if isinstance(v, float) else str(v)


def render(results):
    lines = [
        "| stream | learner | mean error | end error | peak after change | obs to recover | store (max / end) | obs/s |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, label, m, store, rate in results:
        lines.append(
            f"| {name} | {label} | {fmt(m['mean'])} | {fmt(m['end'])} | {fmt(m['peak'])} "
            f"| {fmt(m['recover'])} | {store or '—'} | {rate:,.0f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
