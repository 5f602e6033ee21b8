"""airdropsim.analysis layer."""
