"""Runs one file of the Python package's pytest suite for ctest; exit 77 (ctest: skipped) without pytest."""
import sys

try:
    import pytest
except ImportError:
    print("pytest is not installed for this interpreter (Debian: apt-get install python3-pytest): skipped")
    sys.exit(77)

sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
