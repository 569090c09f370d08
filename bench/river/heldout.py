"""The held-out suite: River's own drift generators and bundled binary data
sets, 10 seeds each. Nothing in DARLING was chosen on these streams.

    python heldout.py generate DIR [--seeds N] [--n OBS]
    python heldout.py score DIR [--jobs J]      # River peers, prequential
    python heldout.py table DIR                 # merges prequential_rust.csv

`generate` writes DIR/manifest.csv and DIR/<name>_stream.csv (x0.., success,
phase) in the format `cargo bench --bench drift_streams -- --replay DIR` reads,
floats in Python's shortest round-trip form, so both sides learn the same
doubles. Booleans and category codes become 0.0/1.0/2.0.

Generated streams (OBS observations, default 2000; a ConceptDriftStream
switches concepts at OBS/2 over a sigmoid of width OBS/20, River's own
transition), seed s for the generator, s + 1000 for the concept after the
change:

- sea: SEA variant 0 (threshold 8) -> variant 2 (threshold 7), 10 % label
  noise (the original SEA setting), 3 attributes.
- hyperplane: Hyperplane, 4 attributes, 2 drifting, mag_change 0.001 (a
  moving plane), noise 5 % and sigma 0.1 (defaults).
- rbf_drift: RandomRBFDrift, 2 classes, 4 attributes, 50 centroids all
  drifting at change_speed 0.001 (MOA's "fast" RBF setting).
- agrawal: Agrawal function 1 -> function 6, attributes salary, commission,
  age and loan (the four that functions 1 and 6 read, of nine).
- stagger: STAGGER function 0 -> function 2, size, color, shape as codes.
- sine: Sine function 0 (SINE1) -> function 2 (SINE2), no noise.
- mixed: Mixed function 0 -> function 1 (the reversed concept).

Bundled data sets (binary, numeric attributes), the rows shuffled with seed s
(so each seed is a different order; the data are a stationary sample):

- bananas: Bananas, both attributes, the first OBS rows of each shuffle.
- phishing: Phishing, all 1250 rows, the first six of its nine attributes
  (empty_server_form_handler, popup_window, https, request_from_other_domain,
  anchor_from_other_domain, is_popular).
"""

import argparse
import csv
import multiprocessing
import random
import sys
import time
from pathlib import Path

import common

PHISHING = ("empty_server_form_handler", "popup_window", "https",
            "request_from_other_domain", "anchor_from_other_domain", "is_popular")
AGRAWAL = ("salary", "commission", "age", "loan")


def drifting(before, after, n, seed):
    from river.datasets import synth

    return synth.ConceptDriftStream(stream=before, drift_stream=after, position=n // 2,
                                    width=max(1, n // 20), seed=seed)


def generators(n, s):
    """name -> (iterable of (x dict, y), attribute keys or None, change_at)."""
    from river import datasets
    from river.datasets import synth

    half = n // 2
    def rows(ds, keys=None, limit=n):
        return (list(ds.take(limit)), keys)
    out = {
        "sea": rows(drifting(synth.SEA(variant=0, noise=0.1, seed=s),
                             synth.SEA(variant=2, noise=0.1, seed=s + 1000), n, s)) + (half,),
        "hyperplane": rows(synth.Hyperplane(seed=s, n_features=4, n_drift_features=2,
                                            mag_change=0.001)) + (None,),
        "rbf_drift": rows(synth.RandomRBFDrift(seed_model=s, seed_sample=s, n_classes=2,
                                               n_features=4, n_centroids=50,
                                               change_speed=0.001)) + (None,),
        "agrawal": rows(drifting(synth.Agrawal(classification_function=1, seed=s),
                                 synth.Agrawal(classification_function=6, seed=s + 1000), n, s),
                        AGRAWAL) + (half,),
        "stagger": rows(drifting(synth.STAGGER(classification_function=0, seed=s),
                                 synth.STAGGER(classification_function=2, seed=s + 1000), n, s),
                        ("size", "color", "shape")) + (half,),
        "sine": rows(drifting(synth.Sine(classification_function=0, seed=s),
                              synth.Sine(classification_function=2, seed=s + 1000), n, s)) + (half,),
        "mixed": rows(drifting(synth.Mixed(classification_function=0, seed=s),
                               synth.Mixed(classification_function=1, seed=s + 1000), n, s)) + (half,),
    }
    for name, ds, keys, limit in (("bananas", datasets.Bananas(), None, n),
                                  ("phishing", datasets.Phishing(), PHISHING, None)):
        data = list(ds)
        random.Random(s).shuffle(data)
        out[name] = (data[:limit], keys, None)
    return out


def generate(directory, seeds, n):
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / "manifest.csv", "w", newline="") as mf:
        manifest = csv.writer(mf)
        manifest.writerow(["name", "stream", "seed", "dims", "observations", "change_at"])
        for s in range(seeds):
            for family, (data, keys, change_at) in generators(n, s).items():
                keys = list(keys or data[0][0].keys())
                name = f"{family}_s{s}"
                with open(directory / f"{name}_stream.csv", "w", newline="") as f:
                    w = csv.writer(f)
                    w.writerow([f"x{d}" for d in range(len(keys))] + ["success", "phase"])
                    for i, (x, y) in enumerate(data):
                        phase = int(change_at is not None and i >= change_at)
                        w.writerow([repr(float(x[k])) for k in keys]
                                   + [int(y is True or y == 1), phase])
                manifest.writerow([name, family, s, len(keys), len(data),
                                   "" if change_at is None else change_at])


def job(args):
    directory, name, dims, seed, label = args
    stream = common.load_stream(directory, name, dims)
    r = common.score(common.make_peer(label, seed), stream)
    return name, label, r["wrong"], r["n"], r["rate"]


def score(directory, jobs):
    meta = common.read_manifest(directory)
    # The slow ensembles first, so the pool ends evenly.
    order = ("SRP", "ARF", "KNN w=1000", "HAT", "KNN w=200")
    work = [(directory, m["name"], m["dims"], m["seed"], label) for label in order for m in meta]
    start = time.perf_counter()
    with open(directory / "prequential_river.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["name", "learner", "wrong", "observations", "obs_per_s"])
        with multiprocessing.Pool(jobs) as pool:
            for done, row in enumerate(pool.imap_unordered(job, work, chunksize=1), 1):
                out.writerow(row[:4] + (f"{row[4]:.0f}",))
                if done % 50 == 0:
                    print(f"{done}/{len(work)} runs, {time.perf_counter() - start:.0f} s",
                          file=sys.stderr, flush=True)
    print(f"River peers: {time.perf_counter() - start:.0f} s wall", file=sys.stderr)


def load_results(directory):
    res = {k: v for k, v in common.read_rust_prequential(directory).items()}
    _, rows = common.read_rows(directory / "prequential_river.csv")
    for name, learner, wrong, n, rate in rows:
        res[(name, learner)] = {"wrong": int(wrong), "n": int(n), "rate": float(rate)}
    return res


def render(directory):
    meta = common.read_manifest(directory)
    res = load_results(directory)
    families = list(dict.fromkeys(m["stream"] for m in meta))
    names = {f: [m["name"] for m in meta if m["stream"] == f] for f in families}
    learners = common.DARLING + common.PEERS
    err = lambda f, l: common.mean(res[(n, l)]["wrong"] / res[(n, l)]["n"] for n in names[f])
    text, verdicts = common.error_table(families, learners, err)
    seeds = len({m["seed"] for m in meta})
    out = [f"Held-out suite, prequential mean error over {seeds} seeds:\n", text]
    at_or_below = sum(v[4] <= 0 for v in verdicts)
    within = sum(v[4] <= 0.10 for v in verdicts)
    out.append(f"\nImproved at or below the best peer on {at_or_below}/{len(verdicts)} streams "
               f"(target: at least 80 %), within 10 % on {within}/{len(verdicts)} (target: all).\n")
    rows = []
    for f in families:
        ratios = [res[(n, "DARLING improved")]["rate"] / res[(n, "ARF")]["rate"] for n in names[f]]
        store = max(res[(n, "DARLING improved")]["store_max"] for n in names[f])
        rows.append([f, f"{common.mean(res[(n, 'DARLING improved')]['rate'] for n in names[f]):,.0f}",
                     f"{common.mean(res[(n, 'ARF')]['rate'] for n in names[f]):,.0f}",
                     f"{min(ratios):.0f}×", f"{common.mean(ratios):.0f}×", store])
    out.append("\nThroughput (prequential loop), improved against ARF, same run:\n")
    out.append(common.table(["stream", "improved obs/s", "ARF obs/s", "min ratio", "mean ratio",
                             "improved store max"], rows))
    text = "".join(out)
    (directory / "results_heldout.md").write_text(text)
    print(text)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("command", choices=("generate", "score", "table"))
    p.add_argument("dir", type=Path)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--n", type=int, default=2000)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    if a.command == "generate":
        generate(a.dir, a.seeds, a.n)
    elif a.command == "score":
        score(a.dir, a.jobs)
    else:
        render(a.dir)


if __name__ == "__main__":
    main()
