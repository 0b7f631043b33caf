"""The benchmark: frame times against baselines, and pictures against a supersampled truth."""
