"""The fidelity and label-map tests on the bpy 4.2 LTS wheel (tools/bpy_wheel.sh: its own
venv; grids written by the 5.0 wheel, since the 4.2 wheel has no OpenVDB Python module)."""

from tier import ROOT, assert_tier_passes


def test_fidelity_tests_pass_on_the_bpy_4_2_wheel():
    assert_tier_passes([str(ROOT / "tools" / "bpy_wheel.sh"), "4.2.23"], "Blender 4.2.23 LTS",
                       timeout=3600, forbid=("failed", "error", "skipped"))
