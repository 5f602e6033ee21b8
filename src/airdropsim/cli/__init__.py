"""airdropsim.cli layer."""
