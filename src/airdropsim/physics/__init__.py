"""airdropsim.physics layer."""
