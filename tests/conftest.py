"""Imported by pytest before any test module."""
# First, before numpy: reflexlib pins the OpenBLAS kernels numpy loads (reflexlib.BLAS_CORE),
# which the search's bits depend on (tests/test_golden.py's chain).
import reflexlib  # noqa: F401

