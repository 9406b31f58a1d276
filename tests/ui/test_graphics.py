"""Multisampling follows the page's WebGL renderer (workbench.ui.graphics)."""

import pytest

from workbench.ui import graphics
from workbench.ui.graphics import GraphicsProbe, is_software
from workbench.ui.view3d import MeshView, SkeletonView


@pytest.fixture(autouse=True)
def multisampled_again():
    yield
    graphics.set_multisampling(True)


@pytest.mark.parametrize("name", [
    "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)",
    "Google SwiftShader", "llvmpipe (LLVM 15.0.6, 256 bits)", "softpipe",
    "ANGLE (Microsoft, Microsoft Basic Render Driver Direct3D11 vs_5_0 ps_5_0)"])
def test_software_renderers_are_recognised(name):
    assert is_software(name)


@pytest.mark.parametrize("name", [
    "ANGLE (Intel, Mesa Intel(R) UHD Graphics 620 (KBL GT2), OpenGL 4.6)",
    "ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0, D3D11)",
    "Apple M1", "AMD Radeon Pro 5500M OpenGL Engine", "", "none", "unknown"])
def test_gpu_renderers_and_no_answer_keep_multisampling(name):
    assert not is_software(name)


def test_a_software_answer_reaches_views_made_before_and_after():
    before = SkeletonView()
    extra = before.stage.add_view(320, 240)[2]
    assert before.stage.renderer._antialias and extra._antialias
    probe = GraphicsProbe()
    probe.renderer = "Google SwiftShader"  # as the page sets it
    assert not before.stage.renderer._antialias and not extra._antialias
    after = MeshView()
    assert not after.stage.renderer._antialias
    assert not graphics.multisampling()


def test_a_gpu_answer_keeps_multisampling():
    view = SkeletonView()
    GraphicsProbe().renderer = "ANGLE (Intel, Mesa Intel(R) UHD Graphics 620 (KBL GT2), OpenGL 4.6)"
    assert view.stage.renderer._antialias and graphics.multisampling()


def test_the_app_shows_the_probe():
    from workbench.ui import Workbench

    app = Workbench()
    assert isinstance(app.graphics, GraphicsProbe)
    assert app.graphics in app.widget.children


def test_every_view_of_a_stage_is_watched_by_its_page_script():
    """Each stage's DrawWhenSeen holds all its renderers (the main one and any
    added view), so every view draws only while on the screen; the page script
    recognises the same software renderers as the kernel."""
    from workbench.ui.view3d import Stage

    stage = Stage(320, 240)
    assert stage.draw_when_seen.renderers == [stage.renderer]
    _, _, second = stage.add_view(200, 150)
    assert stage.draw_when_seen.renderers == [stage.renderer, second]
    assert graphics.SOFTWARE_PATTERN in graphics.DrawWhenSeen._esm
    assert graphics.is_software("ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero)))")
