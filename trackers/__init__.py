"""The benchmark's public API for method authors: what a tracker receives and returns
(:mod:`trackers.protocol`) and the table of methods by name (:mod:`trackers.methods`)."""
