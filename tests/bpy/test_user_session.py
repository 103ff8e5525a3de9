"""The built zip installed into the bpy module as a user installs it; the README's blocks
and examples/ run as written, twice in one process (issue: do no harm)."""

import sys
from pathlib import Path

from no_harm import assert_no_harm, user_session

ROOT = Path(__file__).resolve().parents[2]


def test_readme_and_examples_twice_with_the_installed_zip(built_zip, tmp_path):
    facts = user_session([sys.executable, str(ROOT / "tests" / "user_session.py"), "--",
                          str(ROOT), "--install", str(built_zip)], tmp_path / "home")
    assert_no_harm(facts)
