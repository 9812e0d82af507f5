"""compacta render: a real compaction drawn to PNG, headless."""
import numpy as np
import pytest

import compacta
from compacta import cli


def read_png(path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    return matplotlib.image.imread(str(path))[..., :3]


@pytest.fixture(scope="module")
def recording(small_compaction):
    return small_compaction


def bed_pixels(image):
    """Pixels that are not the white background."""
    return np.any(image < 0.97, axis=2)


def test_render_draws_a_shaded_bed(recording, tmp_path):
    out = tmp_path / "bed.png"
    assert cli.main(["render", recording, "--out", str(out), "--color", "force", "--width", "500"]) == 0
    image = read_png(out)
    assert image.shape[1] >= 500 and image.shape[0] > 200         # the bed, a colour bar and a title
    bed = image[:, :500]
    covered = bed_pixels(bed).mean()
    assert 0.3 < covered < 0.95                                    # a bed with background around it
    assert bed[bed_pixels(bed)].std(axis=0).max() > 0.1            # coloured and shaded, not flat


@pytest.mark.parametrize("color", ["overlap", "coordination", "order", "height", "density"])
def test_every_colouring_renders(recording, tmp_path, color):
    out = tmp_path / f"{color}.png"
    assert cli.main(["render", recording, "--out", str(out), "--color", color, "--width", "240"]) == 0
    assert bed_pixels(read_png(out)[:, :240]).mean() > 0.3


def test_cut_and_force_network(recording, tmp_path):
    with compacta.open(recording) as rec:
        from compacta.render import render
        state = rec[-1]
        info = render(state, str(tmp_path / "cut.png"), color="order", cut=True, force_network=True, width=400)
        y = state.positions[:, 1]
        pairs = state.pairs
        face = (y > -rec.radii.mean()) & (y <= 0)
        in_slice = face[pairs.i] & face[pairs.j] & pairs.nonzero
        assert info["lines"] == int(in_slice.sum()) > 0
        assert info["drawn"] == int((y <= 0).sum())
        # a cut shows about half the particles' fronts; black lines are in the picture
        image = read_png(tmp_path / "cut.png")[:, :400]
        assert (image.max(axis=2) < 0.1).mean() > 0.002


def test_bad_colouring_is_named(recording, tmp_path):
    with pytest.raises(SystemExit):
        cli.main(["render", recording, "--color", "temperature", "--out", str(tmp_path / "x.png")])
    with compacta.open(recording) as rec:
        from compacta.render import render
        with pytest.raises(ValueError, match="unknown colouring"):
            render(rec[-1], str(tmp_path / "x.png"), color="temperature")


def test_force_network_without_cut_draws_only_the_slice(recording, tmp_path):
    from compacta.render import lightened, render
    with compacta.open(recording) as rec:
        state = rec[-1]
        info = render(state, str(tmp_path / "slice.png"), color="force", force_network=True, width=300)
        y = state.positions[:, 1]
        slab = np.abs(y) < rec.radii.mean()
        assert info["drawn"] == int(slab.sum()) < state.n // 2            # the slab's spheres, not the bed
        pairs = state.pairs
        assert info["lines"] == int((slab[pairs.i] & slab[pairs.j] & pairs.nonzero).sum()) > 0
        assert info["visible"] <= info["drawn"]
    # the colour bar is lightened as the spheres are: its darkest colour is the spheres' darkest
    import matplotlib
    dark = matplotlib.colormaps["inferno"](0.0)[:3]
    np.testing.assert_allclose(lightened("inferno", 0.55)(0.0)[:3], np.array(dark) * 0.45 + 0.55)


def test_render_cli_prints_what_it_drew(recording, tmp_path, capsys):
    out = tmp_path / "n.png"
    assert cli.main(["render", recording, "--out", str(out), "--force-network", "--width", "200", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "spheres drawn" in captured.out and "force-network lines" in captured.out
    assert captured.err == ""                                            # --quiet: no progress bar
