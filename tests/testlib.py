"""Helpers shared by the Python test scripts (tests/test_*.py, run by ctest as scripts; their
folder is on sys.path, so `from testlib import ...` finds this file)."""
import json
import os

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(SOURCE, "reports", "fixtures")


def scratch_root():
    """SLOSH_TEST_TMP (ctest sets it inside the build folder), else the system temp dir."""
    d = os.environ.get("SLOSH_TEST_TMP")
    if d:
        os.makedirs(d, exist_ok=True)
    return d or None


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def write_json(path, obj):
    with open(path, "w", encoding="utf-8") as f:
        json.dump(obj, f, indent=1)
