"""Independent, readable NumPy implementations of the core, for cross-checking the C++ results."""
