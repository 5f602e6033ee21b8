"""airdropsim.integrate layer."""
