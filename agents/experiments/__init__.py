"""Experiments over many runs: controlled comparisons across seeds
(:mod:`.sweep`) and their tables and plots (:mod:`.compare`)."""
