"""airdropsim.scenario layer."""
