"""The evaluation harness: runs trackers on a store's videos under docs/PROTOCOL.md, scores
them against the ground truth and writes results folders (docs/RESULTS.md)."""
