"""The benchmark: frame times against baselines, pictures against a supersampled truth,
the world sweep, and the paper's figures."""
