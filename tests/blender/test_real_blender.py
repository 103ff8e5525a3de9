"""The bpy-tier tests inside a real Blender binary (Debian trixie's Blender 4.3, in a
debootstrap root built and cached by tools/real_blender.sh; needs root)."""

from pathlib import Path

from no_harm import assert_no_harm, user_session
from tier import assert_tier_passes

ROOT = Path(__file__).resolve().parents[2]


def test_bpy_tier_passes_in_blender_4_3():
    assert_tier_passes([str(ROOT / "tools" / "real_blender.sh"), "trixie"], "Blender 4.3",
                       timeout=1800)


def test_installed_zip_runs_readme_and_examples_twice_in_blender_4_3(tmp_path):
    """`blender --command extension install-file` into a fresh user config, then the
    README's blocks and examples/ as written, twice in one Blender 4.3 process."""
    facts = user_session([str(ROOT / "tools" / "real_blender.sh"), "trixie", "--as-user"],
                         tmp_path, timeout=1800)
    assert "/4.3/extensions/user_default/volplot/" in facts["volplot_file"]
    assert_no_harm(facts)
    # README's `blender -b --python-expr … -- render …` line wrote the figure and its sidecar
    cli = next(ln for ln in facts["stdout_tail"].splitlines() if ln.startswith("CLI exit"))
    status, pdf, sidecar = cli.split()[2:5]
    assert status == "0" and int(pdf) > 1000 and int(sidecar) > 100, cli
