"""River peers on the tuning streams written by `cargo bench --bench drift_streams`.

Reads DIR/manifest.csv and each stream's observations and query points, scores
every peer (common.PEERS) by the three protocols of
benches/drift_streams/protocol.rs in one pass (prequential; query checkpoints
every 10 observations, after observations 5, 15, 25, ..., on 100 of the 500
query points in turn; every 100 observations on all of them, the paper's
protocol), merges the Rust results (prequential_rust.csv, curves_rust.csv)
and prints three Markdown tables, also written to DIR/results_tuning.md.
These streams (seeds 0 and 1) are the tuning set.

Usage: python drift_streams.py DIR [--jobs J]
"""

import argparse
import csv
import multiprocessing
import time
from pathlib import Path

import common

RECOVERED_WITHIN = 0.05


def job(args):
    directory, name, dims, seed, label = args
    stream = common.load_stream(directory, name, dims)
    queries, truth = common.load_queries(directory, name, dims)
    r = common.score(common.make_peer(label, seed), stream, queries, truth)
    return name, label, r


def recovery(curve, change_at):
    """Peak after the change and observations until the error is back within
    RECOVERED_WITHIN of its value just before it ('never' if it is not)."""
    if change_at is None:
        return None, None
    before = [e for obs, e in curve if obs <= change_at][-1]
    after = [(obs, e) for obs, e in curve if obs > change_at]
    peak = max(e for _, e in after)
    back = next((obs - change_at for obs, e in after if e <= before + RECOVERED_WITHIN), "never")
    return peak, back


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dir", type=Path)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    directory = a.dir
    meta = common.read_manifest(directory)
    res = common.read_rust_prequential(directory)
    curves = {}
    _, rows = common.read_rows(directory / "curves_rust.csv")
    for name, learner, protocol, obs, err, _store in rows:
        curves.setdefault((name, f"DARLING {learner}", protocol), []).append((int(obs), float(err)))
    work = [(directory, m["name"], m["dims"], m["seed"], label)
            for label in ("SRP", "ARF", "KNN w=1000", "HAT", "KNN w=200") for m in meta]
    start = time.perf_counter()
    with open(directory / "curves_river.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["name", "learner", "protocol", "obs", "error"])
        with multiprocessing.Pool(a.jobs) as pool:
            for name, label, r in pool.imap_unordered(job, work, chunksize=1):
                res[(name, label)] = {"wrong": r["wrong"], "n": r["n"], "rate": r["rate"]}
                for protocol in ("every10", "every100"):
                    curves[(name, label, protocol)] = r[protocol]
                    out.writerows((name, label, protocol, o, e) for o, e in r[protocol])
    wall = time.perf_counter() - start
    learners = common.DARLING + common.PEERS
    names = [m["name"] for m in meta]
    change = {m["name"]: m["change_at"] for m in meta}
    parts = [f"Tuning streams (River peers {wall:.0f} s wall, {a.jobs} processes).\n\n"]
    parts.append("Prequential error (each observation predicted before it is learned):\n\n")
    text, _ = common.error_table(names, learners, lambda s, l: res[(s, l)]["wrong"] / res[(s, l)]["n"])
    parts.append(text)
    for protocol, title in (("every10", "Query error at checkpoints every 10 observations (not after a rebuild), mean over the stream"),
                            ("every100", "The paper's protocol: query error every 100 observations, right after the rebuild, mean over the stream")):
        parts.append(f"\n{title}:\n\n")
        text, _ = common.error_table(names, learners,
                                     lambda s, l: common.mean(e for _, e in curves[(s, l, protocol)]))
        parts.append(text)
        rows = []
        for s in names:
            if change[s] is None:
                continue
            cells = []
            for l in learners:
                peak, back = recovery(curves[(s, l, protocol)], change[s])
                cells.append(f"{peak:.3f} / {back}")
            rows.append([s] + cells)
        parts.append(f"\nPeak after the change / observations to recover (within {RECOVERED_WITHIN} of the error before it), {protocol}:\n\n")
        parts.append(common.table(["stream"] + list(learners), rows))
    rows = [[s, f"{res[(s, 'DARLING improved')]['rate']:,.0f}", f"{res[(s, 'DARLING paper')]['rate']:,.0f}",
             f"{res[(s, 'ARF')]['rate']:,.0f}",
             f"{res[(s, 'DARLING improved')]['rate'] / res[(s, 'ARF')]['rate']:.0f}×",
             f"{res[(s, 'DARLING improved')]['store_max']} / {res[(s, 'DARLING improved')]['store_end']}"]
            for s in names]
    parts.append("\nThroughput of the prequential loop (obs/s), same run:\n\n")
    parts.append(common.table(["stream", "improved", "paper", "ARF", "improved / ARF",
                               "improved store max / end"], rows))
    text = "".join(parts)
    (directory / "results_tuning.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
