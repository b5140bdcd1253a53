"""Tools for tests that run the real executables over real topics."""
