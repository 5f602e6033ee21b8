"""airdropsim.report layer."""
