"""Bundled maps: the default map and the paper's figures."""
