"""Pictures of a bed: shaded spheres coloured by a quantity, drawn without a display.

    compacta render run.h5 --step -1 --out bed.png --color order --cut --force-network

The spheres are ray-cast exactly in an orthographic view: every pixel of a sphere's disc gets the depth
and normal of the sphere's front surface there, and a depth buffer keeps the nearest surface, so
overlapping (compacted) spheres intersect correctly. The shading is Lambert plus a Blinn-Phong highlight
from one light. numpy does the depth buffer; matplotlib (Agg, no display) writes the PNG with a colour
bar. VTK's Debian build needs an X display to render (it aborts without one), so it is not used here.

View: the die axis is vertical; the camera looks at the bed from the +y side, raised by `elevation`
degrees. `cut` removes the particles whose centre lies at y > 0 and looks at the cut face from the front.
`force_network` draws the non-zero pair contacts of a slice through the axis as black lines whose width is
proportional to the contact force (a width legend in N beside the picture), over the spheres, lightened so
the lines read (the colour bar is lightened alike). The slice is the slab `|y| < R`, and only its spheres are
drawn, as OVITO's Slice modifier shows a slab; with `cut` it is the cut face's layer -R < y <= 0 in front
of the remaining half.

>>> import os, tempfile
>>> import numpy as np
>>> from compacta.render import render_image
>>> g = np.arange(4) * 2e-3
>>> centres = np.array([(x, y, z) for x in g for y in g for z in g])        # 64 touching spheres
>>> image, info = render_image(centres, np.full(64, 1e-3), centres[:, 2], width=160)
>>> image.shape[1], info["visible"] > 16                     # the spheres in front and on top show
(160, True)
>>> bool(np.ptp(image[..., :3]) > 0.5)                      # shaded: dark and bright pixels
True
"""
from __future__ import annotations

import numpy as np

COLORINGS = {
    # name: (label, colormap)
    "force": ("force carried, sum of contact forces [N]", "inferno"),
    "overlap": ("summed contact overlap / R [1]", "viridis"),
    "coordination": ("non-zero contacts per particle [contacts]", "turbo"),
    "order": ("local order q6 [1]", "viridis"),
    "height": ("height z [mm]", "cividis"),
    "density": ("local density: sphere in its Laguerre cell / cell", "magma"),
}
BACKGROUND = np.array([1.0, 1.0, 1.0])
LIGHT = np.array([-0.45, 0.55, 0.70])          # camera frame: right, up, towards the viewer
CHUNK_PIXELS = 2_000_000                       # depth-buffer entries handled at once (memory bound)


def colour_values(state, color: str) -> np.ndarray:
    """The per-particle quantity a colouring names (NaN where it is undefined)."""
    p = state.particles
    if color == "force":
        return p.force_sum
    if color == "overlap":
        return p.overlap_sum / p.radius
    if color == "coordination":
        return p.contacts.astype(float)
    if color == "order":
        return state.q6
    if color == "height":
        return p.z * 1e3
    if color == "density":
        return p.local_density
    raise ValueError(f"unknown colouring {color!r}: choose one of {', '.join(COLORINGS)}")


def camera(elevation_deg: float):
    """Rows: the right, up and towards-viewer unit vectors of the camera frame (looking from +y)."""
    e = np.radians(elevation_deg)
    return np.array([[1.0, 0.0, 0.0], [0.0, -np.sin(e), np.cos(e)], [0.0, np.cos(e), np.sin(e)]])


def render_image(positions, radii, values, *, width: int = 1200, elevation: float = 20.0, cmap="viridis",
                 vmin=None, vmax=None, margin: float = 0.03, lighten: float = 0.0, progress=None):
    """RGB image (h, w, 3) in [0, 1] of the spheres coloured by values, and a dict with the pixel scale,
    the projection and the number of spheres that show ("visible"). progress: an optional
    callable(done, total) over the spheres ray-cast."""
    import matplotlib
    positions = np.asarray(positions, float).reshape(-1, 3)
    radii = np.asarray(radii, float).reshape(-1)
    values = np.asarray(values, float).reshape(-1)
    if positions.shape[0] == 0:
        raise ValueError("nothing to render: no particles")
    if not (radii.shape[0] == values.shape[0] == positions.shape[0]):
        raise ValueError("positions, radii and values must describe the same particles")
    if not width >= 16:
        raise ValueError(f"width must be at least 16 pixels, got {width}")
    frame = camera(elevation)
    uvw = positions @ frame.T
    lo = (uvw[:, :2] - radii[:, None]).min(axis=0)
    hi = (uvw[:, :2] + radii[:, None]).max(axis=0)
    span = hi - lo
    lo -= margin * span.max()
    span += 2 * margin * span.max()
    scale = (width - 1) / span[0]
    height = max(int(np.ceil(span[1] * scale)) + 1, 8)
    cu = (uvw[:, 0] - lo[0]) * scale                      # pixel column of the centre
    cv = (lo[1] + span[1] - uvw[:, 1]) * scale            # pixel row (rows grow downward)
    cw = uvw[:, 2] * scale
    rp = radii * scale

    finite = np.isfinite(values)
    lo_v = np.nanmin(values) if vmin is None and finite.any() else (vmin if vmin is not None else 0.0)
    hi_v = np.nanmax(values) if vmax is None and finite.any() else (vmax if vmax is not None else 1.0)
    if hi_v <= lo_v:
        hi_v = lo_v + 1.0
    colours = matplotlib.colormaps[cmap]((values - lo_v) / (hi_v - lo_v))[:, :3] if isinstance(cmap, str) \
        else cmap((values - lo_v) / (hi_v - lo_v))[:, :3]
    colours[~finite] = 0.6

    depth = np.full(height * width, -np.inf)
    owner = np.full(height * width, -1, np.int64)
    order = np.argsort(-cw)                          # nearest first: later chunks are mostly hidden
    r_max = int(np.ceil(rp.max())) + 1
    offsets = np.arange(-r_max, r_max + 1)
    du, dv = np.meshgrid(offsets, offsets)
    du, dv = du.ravel(), dv.ravel()
    per_chunk = max(1, CHUNK_PIXELS // du.size)
    for start in range(0, order.size, per_chunk):
        ids = order[start:start + per_chunk]
        col = np.round(cu[ids])[:, None] + du[None, :]
        row = np.round(cv[ids])[:, None] + dv[None, :]
        d2 = (col - cu[ids, None]) ** 2 + (row - cv[ids, None]) ** 2
        inside = (d2 < rp[ids, None] ** 2) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
        sphere = np.broadcast_to(ids[:, None], d2.shape)[inside]
        pixel = (row[inside] * width + col[inside]).astype(np.int64)
        front = cw[sphere] + np.sqrt(rp[sphere] ** 2 - d2[inside])
        keep = front > depth[pixel]                  # in front of what earlier chunks drew
        pixel, front, sphere = pixel[keep], front[keep], sphere[keep]
        if pixel.size == 0:
            if progress:
                progress(min(start + per_chunk, order.size), order.size)
            continue
        by = np.lexsort((front, pixel))              # per pixel, the nearest entry last
        pixel, front, sphere = pixel[by], front[by], sphere[by]
        last = np.flatnonzero(np.r_[pixel[1:] != pixel[:-1], True])
        depth[pixel[last]] = front[last]
        owner[pixel[last]] = sphere[last]
        if progress:
            progress(min(start + per_chunk, order.size), order.size)

    drawn = owner >= 0
    image = np.tile(BACKGROUND, (height * width, 1))
    k = owner[drawn]
    rows, cols = np.divmod(np.flatnonzero(drawn), width)
    normal = np.column_stack([(cols - cu[k]) / rp[k], -(rows - cv[k]) / rp[k], (depth[drawn] - cw[k]) / rp[k]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    light = LIGHT / np.linalg.norm(LIGHT)
    half = light + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    diffuse = np.clip(normal @ light, 0.0, 1.0)
    specular = np.clip(normal @ half, 0.0, 1.0) ** 40
    base = colours[k] * (1 - lighten) + lighten
    image[drawn] = np.clip(base * (0.28 + 0.72 * diffuse[:, None]) + 0.35 * specular[:, None], 0.0, 1.0)
    info = {"scale": scale, "lo": lo, "span": span, "frame": frame, "height": height, "width": width,
            "visible": int(np.unique(k).size), "vmin": lo_v, "vmax": hi_v}
    return image.reshape(height, width, 3), info


def line_width(force, top: float):
    """Line width in points of a contact carrying `force` when the largest in the picture carries `top`."""
    return 0.2 + 4.0 * np.asarray(force, float) / top


def project(points, info) -> np.ndarray:
    """Pixel (column, row) of world points in an image made by render_image."""
    uvw = np.asarray(points, float).reshape(-1, 3) @ info["frame"].T
    return np.column_stack([(uvw[:, 0] - info["lo"][0]) * info["scale"],
                            (info["lo"][1] + info["span"][1] - uvw[:, 1]) * info["scale"]])


def slice_mask(state, cut: bool) -> np.ndarray:
    """The particles of the force network's slice: `|y| < R`, or with a cut the face's layer -R < y <= 0."""
    y = state.positions[:, 1]
    radius = float(state.radii.mean())
    return ((y > -radius) & (y <= 0.0)) if cut else (np.abs(y) < radius)


def lightened(cmap, amount: float):
    """The colour map as the lightened spheres show it: (1 - amount) c + amount white."""
    import matplotlib
    base = matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap
    colours = base(np.linspace(0, 1, 256))
    colours[:, :3] = colours[:, :3] * (1 - amount) + amount
    return matplotlib.colors.ListedColormap(colours)


NETWORK_LIGHTEN = 0.55


def render(state, out: str, color: str = "force", cut: bool = False, force_network: bool = False,
           width: int = 1200, elevation: float | None = None, title: str | None = None, progress=None) -> dict:
    """Render a State to a PNG file; returns the render_image info plus the network's line count and the
    spheres drawn ("drawn": after the cut or the slice; "visible": those that show)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.lines
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if color not in COLORINGS:
        raise ValueError(f"unknown colouring {color!r}: choose one of {', '.join(COLORINGS)}")
    label, cmap = COLORINGS[color]
    values = colour_values(state, color)
    keep = np.ones(state.n, bool)
    if cut:
        keep = state.positions[:, 1] <= 0.0
    in_slice = slice_mask(state, cut) if force_network else None
    if force_network and not cut:
        keep = in_slice                              # only the slice's spheres: its lines lie on them
    if elevation is None:
        elevation = 0.0 if (cut or force_network) else 20.0
    finite = np.isfinite(values[keep])
    vmin = vmax = None
    if color == "force" and finite.any():
        vmin, vmax = 0.0, float(np.percentile(values[keep][finite], 99))   # a few hot spots would wash out the rest
    if not keep.any():
        raise ValueError(f"nothing to render: no particle in the {'slice' if force_network else 'cut'}")
    lighten = NETWORK_LIGHTEN if force_network else 0.0
    image, info = render_image(state.positions[keep], state.radii[keep], values[keep], width=width,
                               elevation=elevation, cmap=cmap, vmin=vmin, vmax=vmax, lighten=lighten,
                               progress=progress)
    info["drawn"] = int(keep.sum())
    h, w = image.shape[:2]
    dpi = 100
    fig = plt.figure(figsize=(w / dpi + 1.6, h / dpi + 0.6), dpi=dpi)
    ax = fig.add_axes([0.0, 0.0, w / (w + 160), h / (h + 60)])
    ax.imshow(image, interpolation="nearest")
    ax.set_axis_off()
    lines = 0
    if force_network:
        pairs = state.pairs
        network = in_slice[pairs.i] & in_slice[pairs.j] & pairs.nonzero
        if network.any():
            ends = np.stack([project(state.positions[pairs.i[network]], info),
                             project(state.positions[pairs.j[network]], info)], axis=1)
            force = pairs.force[network]
            top = float(force.max())
            ax.add_collection(LineCollection(ends, linewidths=line_width(force, top), colors="black",
                                             capstyle="round"))
            lines = int(network.sum())
            samples = [top / 4, top / 2, top]
            handles = [matplotlib.lines.Line2D([], [], color="black", linewidth=line_width(f, top)) for f in samples]
            fig.legend(handles, [f"{f:.3g} N" for f in samples], title="contact force", loc="lower right",
                       fontsize=8, title_fontsize=8, frameon=False)
    cax = fig.add_axes([w / (w + 160) + 0.02, 0.25 if force_network else 0.15, 0.025, 0.6 if force_network else 0.7])
    norm = matplotlib.colors.Normalize(info["vmin"], info["vmax"])
    shown = lightened(cmap, lighten) if lighten else cmap
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=shown), cax=cax, label=label)
    if title is None:   # two lines at most, so that it stays clear of the colour bar's label
        title = f"N = {state.n}, rho = {state.rho:.3f}, step {state.step}" + (", cut at y = 0" if cut else "")
        if force_network:
            title += (f"\nforce network of the slice {'-R < y <= 0' if cut else '|y| < R'}: {lines} contacts "
                      f"among its {int(in_slice.sum())} spheres")
    fig.text(0.01, 1 - 0.5 * 60 / (h + 60), title, va="center", fontsize=9)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    info["lines"] = lines
    return info
