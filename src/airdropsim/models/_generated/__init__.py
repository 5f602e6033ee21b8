"""Generated numeric kernels (see airdropsim.models.codegen)."""
