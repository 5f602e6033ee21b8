"""airdropsim.results layer."""
