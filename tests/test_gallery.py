"""The pictures of README.md and docs/ (issue 30): every image they cite exists and is small, each comes from a
figure of tools/gallery.py, docs/gallery.md is the page the script writes, and the script makes one small
figure again with the committed pixels. Bad input to the script is one line, exit 2, nothing written."""
from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import mesh_path

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SCRIPT = ROOT / "tools" / "gallery.py"

_spec = importlib.util.spec_from_file_location("gallery", SCRIPT)
gallery = importlib.util.module_from_spec(_spec)
sys.modules["gallery"] = gallery  # its dataclasses look their module up
_spec.loader.exec_module(gallery)

#: markdown images and links to image files, and HTML <img src>
IMAGE_REF = re.compile(r"!?\[[^\]]*\]\(([^)\s]+\.(?:png|webp|gif|jpe?g|svg))(?:#[^)]*)?\)|<img[^>]+src=\"([^\"]+)\"",
                       re.I)


def cited_images() -> list[tuple[Path, int, Path]]:
    """(doc, line, resolved path) of every image README.md and docs/*.md cite."""
    out = []
    for doc in DOCS:
        for lineno, line in enumerate(doc.read_text().splitlines(), 1):
            for m in IMAGE_REF.finditer(line):
                ref = m.group(1) or m.group(2)
                if "://" not in ref:
                    out.append((doc, lineno, (doc.parent / ref).resolve()))
    return out


def test_every_cited_image_exists():
    cited = cited_images()
    # the scan finds what it is meant to: the README's first picture, and a docs page's
    assert any(d.name == "README.md" and p.name == "comparison.png" for d, _, p in cited)
    assert any(d.name == "gallery.md" for d, _, _ in cited) and len(cited) >= 10
    missing = [f"{d.relative_to(ROOT)}:{n}: {p}" for d, n, p in cited if not p.is_file()]
    assert not missing, "the docs cite images that are not there:\n" + "\n".join(missing)


def test_the_scan_tells_a_missing_image(tmp_path, monkeypatch):
    doc = tmp_path / "x.md"
    doc.write_text("text ![a](images/none.png) and [b](there.webp) and <img src=\"y.gif\">\n")
    monkeypatch.setattr(sys.modules[__name__], "DOCS", [doc])
    assert [p.name for _, _, p in cited_images()] == ["none.png", "there.webp", "y.gif"]


def test_images_are_small_and_each_is_a_figure_of_the_script():
    files = sorted(p for p in IMAGES.iterdir() if p.is_file())
    sizes = {p.name: p.stat().st_size for p in files}
    assert all(s <= gallery.MAX_BYTES for s in sizes.values()), sizes
    assert sum(sizes.values()) <= gallery.MAX_TOTAL, sum(sizes.values())
    made = {name for f in gallery.FIGURES.values() for name in f.files}
    assert set(sizes) == made, f"in docs/images but no figure's: {set(sizes) - made}; " \
                               f"a figure's but not committed: {made - set(sizes)}"
    cited = {p.name for _, _, p in cited_images() if p.parent == IMAGES}
    assert made <= cited, f"made but shown nowhere: {made - cited}"


def test_the_gallery_page_is_the_one_the_script_writes():
    """docs/gallery.md names, beside each figure, the commands the script runs for it."""
    assert (ROOT / "docs" / "gallery.md").read_text() == gallery.page(), \
        "docs/gallery.md differs from the script's table: python tools/gallery.py --page > docs/gallery.md"


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=900)


def test_the_script_makes_the_pair_again_as_committed(tmp_path):
    """`pair` (two 96×96 renders through `shadelab render`) made again matches the committed PNG.

    Tolerance: at most 1 level in any channel of any pixel, and the same size. The kernels are compiled by
    numba for the CPU they run on (FMA, vector width), which may change the last bit of a float32 lighting
    sum and so round a pixel the other way; on the CPU the figure was made on the pixels are identical.
    tools/pin_images.py's calibration (numba targeting `generic` against the AMD EPYC pins) found no pixel
    more than 1 level off."""
    from PIL import Image

    mesh_path("sphere/sphere-cylcoords-1k.obj")  # examples/sphere-lowpoly.json draws the shared sphere
    r = _run("pair", "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["pair.png"]
    new = np.asarray(Image.open(tmp_path / "pair.png").convert("RGB"), dtype=np.int16)
    old = np.asarray(Image.open(IMAGES / "pair.png").convert("RGB"), dtype=np.int16)
    assert new.shape == old.shape
    diff = np.abs(new - old)
    assert diff.max() <= 1, f"{int((diff > 1).sum())} channel values differ by more than 1 level"


@pytest.mark.parametrize("args, needle", [
    (["nosuch"], "unknown figure 'nosuch'"),
    (["pair", "--bogus"], "unrecognized arguments: --bogus"),
    (["pair", "-o", "{tmp}/missing"], "no such folder"),
    (["pair", "-o", "{tmp}/a-file"], "not a folder"),
    (["pair", "-o", "/proc/self"], "not writable"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, args, needle):
    (tmp_path / "a-file").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    r = _run(*[a.format(tmp=tmp_path) for a in args], cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gallery: ") and needle in lines[0], r.stderr
    assert not r.stdout and sorted(tmp_path.rglob("*")) == before


def test_a_figure_that_fails_leaves_nothing_written(tmp_path, monkeypatch, capsys):
    """All or nothing: the first figure made, the second failing, the folder stays as it was."""
    good = gallery.Figure("good", "t", ["good.png"], ["shadelab x"], "c", lambda w: {"good.png": b"png"})

    def boom(work):
        raise gallery.GalleryError("shadelab y: exit 2: broken")

    bad = gallery.Figure("bad", "t", ["bad.png"], ["shadelab y"], "c", boom)
    monkeypatch.setattr(gallery, "FIGURES", {"good": good, "bad": bad})
    assert gallery.main(["good", "bad", "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["gallery: shadelab y: exit 2: broken (nothing written)"]
    assert list(tmp_path.iterdir()) == []
    assert gallery.main(["good", "-o", str(tmp_path)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["good.png"]
