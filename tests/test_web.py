"""``hcvis serve`` in a real browser: Debian's chromium, headless, driven by playwright.

Each test starts ``hcvis serve`` on a free port of 127.0.0.1, loads its page, reads what
the page shows from the screenshot's pixels, drags handles with real mouse events, and
checks the posed mesh the page exports against :meth:`hcvis.Deformer.deform` of the
moved cage the page saves. Screenshots are kept in pytest's tmp_path (look at them).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from web_browser import (
    browser_missing,
    chromium,
    download,
    drag,
    frames,
    open_page,
    screenshot,
    selected_handle,
    serve,
    view_box,
    viridis_pixels,
    wait_for_frames,
)

pytestmark = [pytest.mark.slow]

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")

needs_browser = pytest.mark.skipif(browser_missing() is not None, reason=str(browser_missing()))


def hcvis_serve(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    from web_browser import server_environment

    return subprocess.run(
        [sys.executable, "-m", "hcvis", "serve", *args], capture_output=True, text=True,
        timeout=timeout, env=server_environment(),
    )


def choose_vertex(page, index: int) -> None:
    """Pick ``index`` in the page's vertex list (a real click on the list, then on it)."""
    page.locator("#vertex-select").click(force=True)  # a real click where it is
    page.get_by_role("option", name=str(index), exact=True).click()


def check_posed_mesh(scene_path: str, mesh_path: str, *, served_scene: str) -> tuple:
    """The exported mesh is the served mesh deformed by the saved scene's moved cage.

    Returns (rest moved vertices, saved moved vertices)."""
    import hcvis
    from hcvis import io

    saved = io.read_scene(scene_path)
    served = io.read_scene(served_scene)
    assert saved.cage == served.cage
    field = hcvis.coordinate_field(served.cage, family=served.family, level=served.level)
    expected = hcvis.Deformer(field, served.mesh).deform(saved.moved_vertices)
    posed = io.read_mesh(mesh_path)
    dim = served.cage.dim
    np.testing.assert_allclose(np.asarray(posed.points)[:, :dim], expected, atol=1e-5, rtol=0)
    # the saved scene's mesh (inline) is the served one at rest
    np.testing.assert_allclose(saved.mesh.points, served.mesh.points, atol=1e-9)
    rest = served.moved_vertices if served.moved_vertices is not None else served.cage.vertices
    return rest, saved.moved_vertices


@needs_browser
def test_the_page_shows_the_field_and_a_handle_dragged_in_chromium_moves_the_mesh(tmp_path):
    scene = os.path.join(DATA, "figure.json")
    with serve(scene) as served, chromium() as page:
        assert served.url.startswith("http://127.0.0.1:") and "?secret=" in served.url
        open_page(page, served.url)
        wait_for_frames(page, 0, settle_s=1.0)
        box = view_box(page)
        first = screenshot(page, str(tmp_path / "1-loaded.png"))
        x0, y0, width, height = (int(v) for v in box)
        view = first[y0:y0 + height, x0:x0 + width]
        # the field: viridis colours over a good part of the view (the figure's body),
        # dark (low coordinate) most of it, some bright near vertex 0
        field_pixels = viridis_pixels(view)
        assert field_pixels.mean() > 0.08, f"{field_pixels.mean():.3f} of the view is viridis"
        handle_before = selected_handle(first, box)

        # select another vertex: its handle turns gold, the field changes
        before = frames(page)
        choose_vertex(page, 5)
        wait_for_frames(page, before)
        second = screenshot(page, str(tmp_path / "2-vertex-5.png"))
        handle = selected_handle(second, box)
        assert np.hypot(handle[0] - handle_before[0], handle[1] - handle_before[1]) > 50
        changed = np.abs(second[y0:y0 + height, x0:x0 + width].astype(int) - view).max(axis=2) > 40
        assert changed.mean() > 0.01

        # drag it with the mouse: right and up
        before = frames(page)
        drag(page, handle, (handle[0] + 70, handle[1] - 45))
        wait_for_frames(page, before)
        third = screenshot(page, str(tmp_path / "3-dragged.png"))
        moved_to = selected_handle(third, box)
        # the handle stays under the cursor
        assert abs(moved_to[0] - (handle[0] + 70)) < 4 and abs(moved_to[1] - (handle[1] - 45)) < 4
        scene_file = download(page, "#scene-button", str(tmp_path))
        mesh_file = download(page, "#export-button", str(tmp_path))

        # the drag is one undo step: Undo puts the handle back, Redo moves it again
        assert page.locator("#redo-button").is_disabled()
        before = frames(page)
        page.click("#undo-button")
        wait_for_frames(page, before)
        undone = selected_handle(screenshot(page, str(tmp_path / "4-undone.png")), box)
        assert np.hypot(undone[0] - handle[0], undone[1] - handle[1]) < 3
        before = frames(page)
        page.click("#redo-button")
        wait_for_frames(page, before)
        redone = selected_handle(screenshot(page, str(tmp_path / "5-redone.png")), box)
        assert np.hypot(redone[0] - moved_to[0], redone[1] - moved_to[1]) < 3
    assert os.path.basename(mesh_file) == "figure_mesh_posed.vtp"
    rest, saved = check_posed_mesh(scene_file, mesh_file, served_scene=scene)
    moved = np.flatnonzero(np.abs(saved - rest).max(axis=1) > 1e-12)
    assert moved.tolist() == [5]
    delta = saved[5] - rest[5]
    # screen right and up is world +x, +y, in proportion (square pixels, no rotation)
    assert delta[0] > 0 and delta[1] > 0
    pixels = np.array([moved_to[0] - handle[0], handle[1] - moved_to[1]])
    scale = delta / pixels
    assert abs(scale[0] / scale[1] - 1) < 0.1, scale


@needs_browser
def test_another_address_is_asked_for_and_without_the_token_the_page_gets_no_frame(tmp_path):
    """A cage and a mesh, served on every interface (--host 0.0.0.0, asked for): the
    address printed carries the token; the page connects only with it (the test connects
    through 127.0.0.1)."""
    import re
    import socket

    cage, mesh = os.path.join(DATA, "simple_cage.csv"), os.path.join(DATA, "simple_mesh.vtp")
    with serve(cage, mesh, "--host", "0.0.0.0") as served, chromium() as page:
        assert served.url.startswith(f"http://{socket.gethostname()}:")
        assert any("any machine that reaches 0.0.0.0" in line for line in served.lines)
        token = re.search(r"\?secret=(\S+)", served.url).group(1)
        assert len(token) >= 32
        local = f"http://127.0.0.1:{served.port}/"
        page.goto(local)
        time.sleep(8)
        has_frame = page.evaluate(
            "() => { const img = document.querySelector('img');"
            " return !!(img && img.src.startsWith('blob:')); }"
        )
        page.screenshot(path=str(tmp_path / "no-token.png"))
        assert not has_frame
        page.goto(f"{local}?secret=wrong-{token}")
        time.sleep(5)
        assert not page.evaluate("() => !!document.querySelector('img')")
        # with it, the same server serves the cage and the mesh
        open_page(page, f"{local}?secret={token}")
        assert "5 vertices" in page.locator("#field-summary").inner_text()
        # the mesh given with the cage is where the page starts, not a step to undo
        assert page.locator("#undo-button").is_disabled()


def test_a_port_in_use_is_one_line_and_exit_2():
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = hcvis_serve(os.path.join(DATA, "simple.json"), "--no-compute", "--port", str(port),
                             timeout=120)
    assert result.returncode == 2, result
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "address already in use" in lines[0], result.stderr


def test_a_bad_scene_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "hcvis-scene", "version": 1}')
    for args, says in (
        ([str(bad)], "'cage' must be"),
        ([str(tmp_path / "missing.json")], "no such file"),
        ([os.path.join(DATA, "figure.json"), "--port", "70000"], "--port must be"),
        ([os.path.join(DATA, "figure.json"), "--host", "http://example:80"], "--host must be"),
    ):
        result = hcvis_serve(*args)
        assert result.returncode == 2, result
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hcvis serve: error:"), result.stderr
        assert says in lines[0]
        assert "Traceback" not in result.stderr + result.stdout


@needs_browser
def test_a_3d_scene_in_chromium_a_dragged_handle_moves_the_mesh(tmp_path):
    scene = os.path.join(DATA, "3d", "airplane.json")
    with serve(scene) as served, chromium() as page:
        open_page(page, served.url)
        wait_for_frames(page, 0, settle_s=1.0)
        box = view_box(page)
        first = screenshot(page, str(tmp_path / "1-loaded.png"))
        x0, y0, width, height = (int(v) for v in box)
        assert viridis_pixels(first[y0:y0 + height, x0:x0 + width]).mean() > 0.03
        before = frames(page)
        choose_vertex(page, 4)
        wait_for_frames(page, before)
        handle = selected_handle(screenshot(page, str(tmp_path / "2-vertex-4.png")), box)
        before = frames(page)
        drag(page, handle, (handle[0] + 50, handle[1] - 40))
        wait_for_frames(page, before)
        moved_to = selected_handle(screenshot(page, str(tmp_path / "3-dragged.png")), box)
        assert abs(moved_to[0] - (handle[0] + 50)) < 5 and abs(moved_to[1] - (handle[1] - 40)) < 5
        scene_file = download(page, "#scene-button", str(tmp_path))
        mesh_file = download(page, "#export-button", str(tmp_path))
    rest, saved = check_posed_mesh(scene_file, mesh_file, served_scene=scene)
    moved = np.flatnonzero(np.abs(saved - rest).max(axis=1) > 1e-12)
    assert moved.tolist() == [4]


@needs_browser
def test_compute_at_another_level_and_colour_the_mesh_from_the_page(tmp_path):
    """Start uncomputed, compute at level 5 from the page (progress shown), colour the
    mesh by displacement."""
    with serve(os.path.join(DATA, "simple.json"), "--no-compute") as served, chromium() as page:
        open_page(page, served.url)
        summary = page.locator("#field-summary")
        assert "not computed" in summary.inner_text()
        level = page.locator("#level-field")
        level.fill("5")
        level.press("Tab")
        seen = []
        page.click("#compute-button")
        deadline = time.monotonic() + 120
        while "level 5" not in summary.inner_text():
            seen.append(page.locator("#message").inner_text())
            assert time.monotonic() < deadline, seen
            time.sleep(0.05)
        assert "harmonic coordinates of 5 vertices, level 5" in summary.inner_text()
        assert any("%" in text for text in seen) or "done" in " ".join(seen), seen
        wait_for_frames(page, 0, settle_s=1.0)
        box = view_box(page)
        plain = screenshot(page, str(tmp_path / "1-computed.png"))
        before = frames(page)
        page.locator("#colouring-select").click(force=True)
        page.get_by_role("option", name="displacement", exact=True).click()
        wait_for_frames(page, before)
        coloured = screenshot(page, str(tmp_path / "2-displacement.png"))
        x0, y0, width, height = (int(v) for v in box)
        changed = np.abs(coloured[y0:y0 + height, x0:x0 + width].astype(int)
                         - plain[y0:y0 + height, x0:x0 + width]).max(axis=2) > 40
        assert changed.mean() > 0.005


def test_a_token_that_begins_with_a_dash_reaches_trame_whole():
    """secrets.token_urlsafe begins with '-' one start in 64: trame's argparse read
    ``--authKey -abc`` as a missing value and printed its usage (seen in a benchmark run)."""
    pytest.importorskip("trame")
    from trame.app import get_server

    from hcvis.web.app import trame_arguments

    server = get_server("hcvis-token-test", client_type="vue3")
    options, _ = server.cli.parse_known_args(trame_arguments("-Xy_9-token"))
    assert options.authKey == "-Xy_9-token"


@needs_browser
def test_a_field_computed_elsewhere_is_served_as_it_is(tmp_path):
    """The cluster path: hcvis compute writes a .vtkhdf, hcvis serve FIELD MESH shows it
    without computing again (its level 5, not the default 7; no progress printed)."""
    field_path = tmp_path / "simple.vtkhdf"
    computed = subprocess.run(
        [sys.executable, "-m", "hcvis", "compute", os.path.join(DATA, "simple_cage.csv"),
         "--level", "5", "-o", str(field_path), "-q"], capture_output=True, text=True, timeout=120,
    )
    assert computed.returncode == 0, computed.stderr
    with serve(str(field_path), os.path.join(DATA, "simple_mesh.vtp")) as served, \
            chromium() as page:
        open_page(page, served.url)
        summary = page.locator("#field-summary").inner_text()
        assert "harmonic coordinates of 5 vertices, level 5; mesh" in summary, summary
        assert not any("%" in line or "solving" in line for line in served.lines), served.lines
