"""What the tuning and the held-out runs share: the peers, the CSV formats, the
scoring protocols (the same as benches/drift_streams/protocol.rs) and the tables.

Peers, each at River 0.26.1's documented defaults (only the kNN window is set,
as the comparison asks for two windows):

- ARF: forest.ARFClassifier(seed)
- HAT: tree.HoeffdingAdaptiveTreeClassifier(seed)
- KNN w=200, KNN w=1000: neighbors.KNNClassifier(engine=LazySearch(window_size=w)),
  5 neighbours (the default)
- SRP: ensemble.SRPClassifier(seed), Streaming Random Patches, River's
  drift-aware ensemble that needs no base model to be chosen (10 Hoeffding
  trees on random subspaces and bootstraps, ADWIN drift detection per member).

A River model may answer None before it has seen both classes: that counts as
infeasible, as DARLING's answer before its first tree.
"""

import csv
import time
from pathlib import Path

CHECK_EVERY = 10
CHECK_OFFSET = 5
SLICE = 100
PAPER_EVERY = 100
PEERS = ("ARF", "HAT", "KNN w=200", "KNN w=1000", "SRP")
DARLING = ("DARLING improved", "DARLING paper")


def make_peer(label, seed):
    from river import ensemble, forest, neighbors, tree

    if label == "ARF":
        return forest.ARFClassifier(seed=seed)
    if label == "HAT":
        return tree.HoeffdingAdaptiveTreeClassifier(seed=seed)
    if label == "KNN w=200":
        return neighbors.KNNClassifier(engine=neighbors.LazySearch(window_size=200))
    if label == "KNN w=1000":
        return neighbors.KNNClassifier(engine=neighbors.LazySearch(window_size=1000))
    if label == "SRP":
        return ensemble.SRPClassifier(seed=seed)
    raise ValueError(f"unknown peer {label!r}")


def read_rows(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        return header, list(reader)


def read_manifest(directory):
    """Rows of manifest.csv as dicts (name, stream, seed, dims, observations, change_at)."""
    with open(Path(directory) / "manifest.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["seed"], r["dims"], r["observations"] = int(r["seed"]), int(r["dims"]), int(r["observations"])
        r["change_at"] = int(r["change_at"]) if r["change_at"] else None
    return rows


def load_stream(directory, name, dims):
    _, rows = read_rows(Path(directory) / f"{name}_stream.csv")
    return [
        ({f"x{d}": float(r[d]) for d in range(dims)}, r[dims] == "1", int(r[dims + 1]))
        for r in rows
    ]


def load_queries(directory, name, dims):
    _, rows = read_rows(Path(directory) / f"{name}_queries.csv")
    queries = [{f"x{d}": float(r[d]) for d in range(dims)} for r in rows]
    truth = [[r[dims] == "1" for r in rows], [r[dims + 1] == "1" for r in rows]]
    return queries, truth


def predict(model, x):
    return model.predict_one(x) is True


def query_error(model, queries, truth, lo, hi):
    return sum(predict(model, queries[q]) != truth[q] for q in range(lo, hi)) / (hi - lo)


def score(model, stream, queries=None, truth=None):
    """One pass: prequential wrong count, obs/s of the predict-then-learn loop,
    and (with queries) the every-10 and every-100 checkpoints as (obs, error)."""
    wrong, busy, every10, every100 = 0, 0.0, [], []
    for i, (x, y, phase) in enumerate(stream):
        start = time.perf_counter()
        wrong += predict(model, x) != y
        model.learn_one(x, y)
        busy += time.perf_counter() - start
        seen = i + 1
        if queries is None:
            continue
        t = truth[phase]
        if seen % CHECK_EVERY == CHECK_OFFSET:
            first = (seen // CHECK_EVERY) % (len(t) // SLICE) * SLICE
            every10.append((seen, query_error(model, queries, t, first, first + SLICE)))
        if seen % PAPER_EVERY == 0:
            every100.append((seen, query_error(model, queries, t, 0, len(t))))
    return {"wrong": wrong, "n": len(stream), "rate": len(stream) / busy,
            "every10": every10, "every100": every100}


def read_rust_prequential(directory):
    """(name, learner label) -> dict(wrong, n, rate, store_max, store_end)."""
    out = {}
    _, rows = read_rows(Path(directory) / "prequential_rust.csv")
    for name, learner, wrong, n, rate, smax, send in rows:
        out[(name, f"DARLING {learner}")] = {
            "wrong": int(wrong), "n": int(n), "rate": float(rate),
            "store_max": int(smax), "store_end": int(send),
        }
    return out


def mean(values):
    values = list(values)
    return sum(values) / len(values)


def fmt(v, spec=".4f"):
    if v is None:
        return "—"
    return format(v, spec) if isinstance(v, float) else str(v)


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def error_table(streams, learners, value):
    """Markdown table: one row per stream, one column per learner, the best
    peer and the improved variant's margin over it; value(stream, learner)."""
    header = ["stream"] + list(learners) + ["best peer", "improved vs best peer"]
    rows, verdicts = [], []
    for s in streams:
        vals = {l: value(s, l) for l in learners}
        peers = {l: v for l, v in vals.items() if l in PEERS}
        best = min(peers, key=peers.get)
        imp = vals["DARLING improved"]
        margin = (imp - peers[best]) / peers[best] if peers[best] > 0 else (0.0 if imp == 0 else float("inf"))
        verdicts.append((s, imp, best, peers[best], margin))
        rows.append([s] + [fmt(vals[l]) for l in learners] + [best, f"{margin:+.1%}"])
    return table(header, rows), verdicts
