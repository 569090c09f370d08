"""River peers on the tuning streams written by `cargo bench --bench drift_streams`.

Reads DIR/manifest.csv and each stream's observations and query points, scores
every peer (common.PEERS) by the three protocols of
benches/drift_streams/protocol.rs in one pass (prequential; query checkpoints
every 10 observations, after observations 5, 15, 25, ..., on 100 of the 500
query points in turn; every 100 observations on all of them, the paper's
protocol), merges the Rust results (prequential_rust.csv, curves_rust.csv)
and prints three Markdown tables, also written to DIR/results_tuning.md.
These streams (seeds 0 and 1) are the tuning set.

Usage: python drift_streams.py score DIR [--jobs J]   # River peers, saved
       python drift_streams.py table DIR              # merges the Rust results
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


def score(directory, jobs):
    meta = common.read_manifest(directory)
    work = [(directory, m["name"], m["dims"], m["seed"], label)
            for label in ("SRP", "ARF", "KNN w=1000", "HAT", "KNN w=200") for m in meta]
    start = time.perf_counter()
    with open(directory / "curves_river.csv", "w", newline="") as f, \
            open(directory / "prequential_river.csv", "w", newline="") as g:
        out, preq = csv.writer(f), csv.writer(g)
        out.writerow(["name", "learner", "protocol", "obs", "error"])
        preq.writerow(["name", "learner", "wrong", "observations", "obs_per_s"])
        with multiprocessing.Pool(jobs) as pool:
            for name, label, r in pool.imap_unordered(job, work, chunksize=1):
                preq.writerow([name, label, r["wrong"], r["n"], f"{r['rate']:.0f}"])
                for protocol in ("every10", "every100"):
                    out.writerows((name, label, protocol, o, e) for o, e in r[protocol])
    print(f"River peers: {time.perf_counter() - start:.0f} s wall, {jobs} processes")


def load(directory):
    res = common.read_rust_prequential(directory)
    _, rows = common.read_rows(directory / "prequential_river.csv")
    for name, learner, wrong, n, rate in rows:
        res[(name, learner)] = {"wrong": int(wrong), "n": int(n), "rate": float(rate)}
    curves = {}
    _, rows = common.read_rows(directory / "curves_rust.csv")
    for name, learner, protocol, obs, err, _store in rows:
        curves.setdefault((name, f"DARLING {learner}", protocol), []).append((int(obs), float(err)))
    _, rows = common.read_rows(directory / "curves_river.csv")
    for name, learner, protocol, obs, err in rows:
        curves.setdefault((name, learner, protocol), []).append((int(obs), float(err)))
    return res, curves


def render(directory):
    meta = common.read_manifest(directory)
    res, curves = load(directory)
    learners = common.DARLING + common.PEERS
    names = [m["name"] for m in meta]
    change = {m["name"]: m["change_at"] for m in meta}
    parts = ["Tuning streams (seeds 0 and 1).\n\n"]
    parts.append("Prequential error (each observation predicted before it is learned):\n\n")
    text, _ = common.error_table(names, learners, lambda s, l: res[(s, l)]["wrong"] / res[(s, l)]["n"])
    parts.append(text)
    for protocol, title in (("every10", "Query error at checkpoints every 10 observations (not after a rebuild), mean over the stream"),
                            ("every100", "The paper's protocol: query error every 100 observations, right after the rebuild, mean over the stream")):
        parts.append(f"\n{title}:\n\n")
        text, verdicts = common.error_table(names, learners,
                                            lambda s, l: common.mean(e for _, e in curves[(s, l, protocol)]))
        parts.append(text)
        if protocol == "every10":
            met = sum(v[4] <= 0 for v in verdicts)
            parts.append(f"\nImproved at or below the best peer on {met}/{len(verdicts)} tuning streams (target: all).\n")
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
    parts.append("\nThroughput of the prequential loop (obs/s):\n\n")
    parts.append(common.table(["stream", "improved", "paper", "ARF", "improved / ARF",
                               "improved store max / end"], rows))
    text = "".join(parts)
    (directory / "results_tuning.md").write_text(text)
    print(text)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("command", choices=("score", "table"))
    p.add_argument("dir", type=Path)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    if a.command == "score":
        score(a.dir, a.jobs)
    else:
        render(a.dir)


if __name__ == "__main__":
    main()
