#!/usr/bin/env python3
"""Writes plugins/vrnn/models/cmu_actions.tsv: an action label per CMU trial, from CMU's own
trial descriptions (../shared/data/cmu-index/cmu_trials.tsv, derived from the listing in
DragonForgedTheArtist/IClone-CMU-Mocap, itself CMU's index at mocap.cs.cmu.edu).

Method: a description gets an action when it names the words of exactly one action below
(whole words, case ignored); one naming two actions ("jump, balance", "run and jump") or none
("climb", "laugh") gets no label, and such clips train without one. Folders whose files
carry no CMU trial number (the acRNN conversion renamed them 01.bvh...) are labelled by the
folder, which that source names after the motion.

Usage: scripts/cmu_action_labels.py [cmu_trials.tsv] [out.tsv]
"""
import csv
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ACTIONS = {
    "walk": {"walk", "walking", "walks", "stride", "strides", "marching", "march"},
    "run": {"run", "running", "runs", "jog", "jogging"},
    "jump": {"jump", "jumps", "jumping", "hop", "hops", "hopping", "jumpforward", "leap", "leaps"},
    "kick": {"kick", "kicks", "kicking"},
    "dance": {"dance", "dances", "dancing", "salsa", "waltz", "tango", "charleston"},
    "martial_arts": {"karate", "kata", "heiansyodan", "heian", "martial", "kung", "taichi", "tai"},
    "balance": {"balance", "balancing"},
    "box": {"boxing", "box", "punch", "punching", "punches"},
}
# Folders of the shared data whose files have no trial number (acRNN's Daz conversion):
# the source's folder names say what they hold.
FOLDERS = {"salsa": "dance", "indian": "dance", "martial": "martial_arts"}


def action_of(description):
    words = set(re.findall(r"[a-z]+", description.lower()))
    found = [name for name, keys in ACTIONS.items() if words & keys]
    return found[0] if len(found) == 1 else None


def main():
    source = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared" / "data" / "cmu-index" / "cmu_trials.tsv"
    target = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "plugins" / "vrnn" / "models" / "cmu_actions.tsv"
    rows = []
    with open(source, newline="") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            action = action_of(row["description"])
            if action:
                rows.append((row["trial"], action, row["description"]))
    with open(target, "w", newline="") as out:
        out.write("# Action labels of CMU trials, from CMU's trial descriptions by scripts/cmu_action_labels.py (its\n")
        out.write("# docstring gives the method). key: a trial (SS_TT, as in the file names) or a folder (name/).\n")
        out.write("key\taction\tdescription\n")
        for key, action, description in rows:
            out.write(f"{key}\t{action}\t{description}\n")
        for folder, action in FOLDERS.items():
            out.write(f"{folder}/\t{action}\tfolder of acRNN's CMU conversion (papagina/Auto_Conditioned_RNN_motion)\n")
    counts = {}
    for _, action, _ in rows:
        counts[action] = counts.get(action, 0) + 1
    print(f"{len(rows)} trials labelled:", ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))


if __name__ == "__main__":
    main()
