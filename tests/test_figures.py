"""The report's figures, read as a reviewer would: rendered and checked with matplotlib.

Every figure of ``casbeam reproduce`` is built by the same functions the report uses, on
the paper's data (a coarser tension grid and shorter robustness simulations than the full
report: the layout logic is the same), drawn at the report's resolution and checked for

* text overlapping other text (titles, axis and tick labels, notes, cell values, end
  labels, legends, colour bars), measured with ``get_window_extent``;
* legends, notes and zoom insets covering a plotted line (every vertex of every line,
  sampled densely along each segment, in display space);
* an axis without a label or a unit (numeric tick labels need ``[unit]`` in the label;
  categorical axes such as "config 1", "mode 3" need none);
* a figure without a title;

plus what the issue names for each figure.

Tolerances: overlaps are tested with 1 px of slack (anti-aliased glyph edges touch at
0.5 px); the equal-aspect check allows 1 % (the pixel rounding of an axes about 300 px
high); colours of branches in the same line style must differ by 0.25 in RGB (the
distance between tab:blue and tab:cyan, the closest pair of the palettes, is 0.30).
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np
import pytest

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from matplotlib.text import Annotation, Text  # noqa: E402

import casbeam  # noqa: E402
from casbeam import paper, report  # noqa: E402

DPI = 110  # the report's savefig dpi: text widths depend on it (font hinting)
SLACK = 1.0  # px
SAVE_TO = os.environ.get("CASBEAM_FIGURES_DIR")  # set it to look at the figures tested


# ------------------------------------------------------------------------------ the figures
@pytest.fixture(scope="module")
def figures():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the design case warns about the slack cable
        statics = {c: casbeam.solve_elastica(paper.TABLE1_BEAM,
                                             cable=paper.cable(c, paper.config_tension(c)),
                                             tip_mass=paper.TIP_MASS) for c in range(1, 7)}
        tab = report._table2_data()
        study = report._tension_data(11)
        case = casbeam.paper_design_case("as_reproduced", "riccati")
        rob = casbeam.robustness_sweep(case.controller, configs=(1, 2, 3, 4, 5, 6),
                                       random_duration=2.0)
    figs = {"shapes": report._shapes_figure(statics), "table2_errors": report._table2_figure(tab),
            "frequency_tension": report._tension_figure(study)}
    figs.update({f"control_{k}": f for k, f in report._control_figures(case).items()})
    figs["robustness"] = report._robustness_figure(rob, case)
    for name, fig in figs.items():
        if SAVE_TO:
            fig.savefig(f"{SAVE_TO}/{name}.png", dpi=DPI, bbox_inches="tight")
        fig.set_dpi(DPI)
        fig.canvas.draw()  # after the savefig: a tight bbox leaves the artists shifted
    yield {"figs": figs, "case": case, "rob": rob, "tab": tab, "study": study}
    plt.close("all")


# ------------------------------------------------------------------------------ the linter
def _all_axes(fig):
    out = []

    def walk(ax):
        out.append(ax)
        for child in ax.child_axes:
            walk(child)

    for ax in fig.axes:
        walk(ax)
    return out


def _is_colorbar(ax):
    return getattr(ax, "_colorbar", None) is not None


def _overlap(a, b, slack=SLACK):
    return (a.x0 < b.x1 - slack and b.x0 < a.x1 - slack
            and a.y0 < b.y1 - slack and b.y0 < a.y1 - slack)


def _texts(fig, renderer):
    """(bbox, description) of every visible text and legend of the figure."""
    items = []

    def add(t, what):
        if isinstance(t, Text) and t.get_visible() and t.get_text().strip():
            # an annotation's own extent includes its arrow: the text alone
            bb = Text.get_window_extent(t, renderer)
            if bb.width > 0 and bb.height > 0:
                items.append((bb, f"{what} {t.get_text()!r}"))

    if fig._suptitle is not None:
        add(fig._suptitle, "suptitle")
    for leg in fig.legends:
        items.append((leg.get_window_extent(renderer), "figure legend"))
    for ax in _all_axes(fig):
        for t in (ax.title, ax._left_title, ax._right_title):
            add(t, "title")
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_visible():
                add(axis.label, "axis label")
                add(axis.get_offset_text(), "offset text")
                lo, hi = sorted(axis.get_view_interval())
                for tick in axis.get_major_ticks():
                    loc = tick.get_loc()
                    if lo - 1e-12 * abs(hi - lo) <= loc <= hi + 1e-12 * abs(hi - lo):
                        add(tick.label1, "tick label")
                        add(tick.label2, "tick label")
        for t in ax.texts:
            add(t, "text")
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            items.append((leg.get_window_extent(renderer), "legend"))
    return items


def _line_points(ax, n_per_px=1.0):
    """Display coordinates of the visible part of ``ax``'s lines, sampled every pixel."""
    box = ax.bbox
    pts = []
    for ln in ax.get_lines():
        if not ln.get_visible():
            continue
        p = ax.transData.transform(ln.get_xydata())
        ok = np.isfinite(p).all(axis=1)
        seg = ok[:-1] & ok[1:]
        a, b = p[:-1][seg], p[1:][seg]
        chunks = [p[ok]]
        if len(a):
            k = np.clip(np.ceil(np.hypot(*(b - a).T) * n_per_px).astype(int), 1, 4000)
            i = np.repeat(np.arange(len(a)), k)
            t = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k, k)
            chunks.append(a[i] + t[:, None] * (b[i] - a[i]))
        q = np.concatenate(chunks)
        inside = ((q[:, 0] >= box.x0) & (q[:, 0] <= box.x1)
                  & (q[:, 1] >= box.y0) & (q[:, 1] <= box.y1))
        pts.append(q[inside])
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _covers(bb, pts, slack=SLACK):
    return int(np.sum((pts[:, 0] > bb.x0 + slack) & (pts[:, 0] < bb.x1 - slack)
                      & (pts[:, 1] > bb.y0 + slack) & (pts[:, 1] < bb.y1 - slack)))


_NUMERIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)(e[-+]?\d+)?|10\^[-+]?\d+|[-+]?\d+(\.\d+)?\s?%?")


def _is_numeric(text):
    t = text.replace("\u2212", "-").replace("$", "").replace("\\mathdefault", "")
    t = t.replace("{", "").replace("}", "").replace("\\times", "x").strip()
    return bool(_NUMERIC.fullmatch(t))


def lint(fig, name):
    """Every problem of ``fig`` as a list of strings (empty: a reviewer's figure)."""
    renderer = fig.canvas.get_renderer()
    problems = []
    items = _texts(fig, renderer)
    for i in range(len(items)):
        for j in range(i + 1, len(items)):
            (a, wa), (b, wb) = items[i], items[j]
            if _overlap(a, b):
                problems.append(f"{name}: {wa} overlaps {wb}")
    axes = _all_axes(fig)
    for ax in axes:
        # legends, notes and insets of the axes sharing this box must not cover their lines
        same_box = [a for a in axes if a.bbox.bounds == ax.bbox.bounds]
        pts = np.concatenate([_line_points(a) for a in same_box])
        covers = [(a.get_legend().get_window_extent(renderer), "legend") for a in same_box
                  if a.get_legend() is not None]
        covers += [(Text.get_window_extent(t, renderer), f"text {t.get_text()!r}")
                   for a in same_box for t in a.texts if not isinstance(t, Annotation)]
        covers += [(c.get_tightbbox(renderer), "inset") for a in same_box for c in a.child_axes]
        for bb, what in covers:
            n = _covers(bb, pts)
            if n:
                problems.append(f"{name}: {what} covers {n} points of plotted lines")
        for c in ax.child_axes:  # nothing of the parent drawn over an inset
            for bb, what in _texts_of(ax, renderer):
                if _overlap(bb, c.get_tightbbox(renderer)):
                    problems.append(f"{name}: {what} overlaps the inset")
        # labels with units
        for axis, which in ((ax.xaxis, "x"), (ax.yaxis, "y")):
            labels = [t.get_text() for t in axis.get_ticklabels() if t.get_visible()
                      and t.get_text().strip()]
            if not axis.get_visible() or not labels:
                continue
            if all(_is_numeric(t) for t in labels):
                if not re.search(r"\[[^\]]+\]", axis.get_label_text()):
                    problems.append(f"{name}: {which} axis {axis.get_label_text()!r} "
                                    "has no [unit]")
    main = [a for a in fig.axes if not _is_colorbar(a)
            and not any(b.bbox.bounds == a.bbox.bounds for b in fig.axes[:fig.axes.index(a)])]
    has_suptitle = fig._suptitle is not None and fig._suptitle.get_text().strip()
    if not has_suptitle and not all(a.get_title().strip() for a in main):
        problems.append(f"{name}: no title")
    return problems


def _texts_of(ax, renderer):
    out = [(ax.get_legend().get_window_extent(renderer), "legend")] if ax.get_legend() else []
    return out + [(Text.get_window_extent(t, renderer), f"text {t.get_text()!r}")
                  for t in ax.texts]


# ------------------------------------------------------------------------------ the tests
NAMES = ("shapes", "table2_errors", "frequency_tension", "control_weights",
         "control_singular_values", "control_impulse", "control_random", "robustness")


@pytest.mark.parametrize("name", NAMES)
def test_report_figure_passes_the_lint(figures, name):
    assert lint(figures["figs"][name], name) == []


def test_lint_catches_what_it_checks():
    # the checker itself: a figure with every fault is reported for every fault
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1], label="a line through the legend")
    ax.legend(loc="center")
    ax.text(0.5, 0.5, "note on the data", transform=ax.transAxes)
    ax.set_xlabel("x")  # numeric ticks, no unit; no title
    fig.set_dpi(DPI)
    fig.canvas.draw()
    found = "\n".join(lint(fig, "bad"))
    assert "legend covers" in found and "overlaps" in found
    assert "has no [unit]" in found and "no title" in found
    plt.close(fig)


def test_shapes_equal_aspect_labelled_markers_legend_outside(figures):
    fig = figures["figs"]["shapes"]
    ax = fig.axes[0]
    # one metre is as long in x as in y on the screen
    (x0, y0), (x1, y1) = ax.transData.transform([[0.0, 0.0], [1.0, 1.0]])
    assert abs((x1 - x0) / (y1 - y0) - 1.0) < 0.01
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "clamp (origin)" in labels and "cable anchor" in labels
    assert len(labels) == len(set(labels)) == 6 + 3
    renderer = fig.canvas.get_renderer()
    assert not _overlap(ax.get_legend().get_window_extent(renderer), ax.bbox)


def test_table2_colours_cover_the_data_and_cells_print_values(figures):
    fig, tab = figures["figs"]["table2_errors"], figures["tab"]
    panels = [a for a in fig.axes if not _is_colorbar(a)]
    for ax, v in zip(panels, paper.VARIANTS):
        err = np.array(tab[v]["percent_error_vs_table2"], dtype=float)
        im = ax.get_images()[0]
        assert im.norm.vmin <= np.nanmin(err) and im.norm.vmax >= np.nanmax(err)
        assert im.norm.vmax == -im.norm.vmin  # symmetric: white is zero error
        values = [float(t.get_text()) for t in ax.texts if t.get_text() != "n/a"]
        assert len(ax.texts) == err.size
        np.testing.assert_allclose(sorted(values), sorted(np.round(err[np.isfinite(err)], 1)),
                                   atol=0.051)  # printed to 0.1 %
    assert np.nanmax(np.abs(np.array(tab["as_stated"]["percent_error_vs_table2"],
                                     dtype=float))) > 25  # the case the issue saw clipped


def test_frequency_tension_labels_colours_and_one_short_legend(figures):
    fig, study = figures["figs"]["frequency_tension"], figures["study"]
    left, right = fig.axes[:2]
    assert left.get_legend() is None
    entries = [t.get_text() for t in right.get_legend().get_texts()]
    assert entries == ["in-plane (ip)", "out-of-plane (op)"]  # no per-mode repetition
    for ax in (left, right):
        lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("mode")]
        assert len(lines) == 10
        for style in ("-", "--"):
            cols = [np.array(to_rgb(ln.get_color())) for ln in lines
                    if ln.get_linestyle() == style]
            d = min(np.linalg.norm(a - b) for k, a in enumerate(cols) for b in cols[k + 1:])
            assert d > 0.25, f"two {style!r} branches have nearly the same colour ({d:.2f})"
        # a label sits at its branch's end (display y, 1 px), or it was moved because its
        # neighbour was in the way: then it is packed against a neighbour (within 1.6 label
        # heights), not pushed further than needed
        anns = [t for t in ax.texts if isinstance(t, Annotation)]
        assert len(anns) == 10
        renderer = fig.canvas.get_renderer()
        centres = sorted(((b.y0 + b.y1) / 2, b.height, ax.transData.transform(a.xy)[1])
                         for a in anns for b in [Text.get_window_extent(a, renderer)])
        aligned = 0
        for k, (yc, h, y_end) in enumerate(centres):
            if abs(yc - y_end) <= SLACK:
                aligned += 1
                continue
            near = [abs(yc - centres[i][0]) for i in (k - 1, k + 1) if 0 <= i < len(centres)]
            assert min(near) <= 1.6 * h, "a label was moved further than its neighbour needs"
        assert aligned >= (3 if ax is left else 1)
    assert np.shape(study.frequencies_hz) == (11, 10)


def test_control_figures_state_transfer_configuration_and_units(figures):
    figs = figures["figs"]
    w = figs["control_weights"]
    ax, twin = w.axes[0], w.axes[1]
    assert "[1/m]" in ax.get_ylabel() and "[1/N]" in ax.get_ylabel()
    assert "[m/N]" in twin.get_ylabel()  # the plant on its own axis, in its own unit
    assert "config 2" in ax.get_title() and "u -> sensor" in ax.get_title()
    sv = figs["control_singular_values"].axes[0]
    assert "config 2" in sv.get_title() and "tip forces" in sv.get_title()
    assert "->" in sv.get_title()


def test_impulse_closed_loop_visible_in_a_zoom_and_one_unit(figures):
    case = figures["case"]
    ax = figures["figs"]["control_impulse"].axes[0]
    assert len(ax.child_axes) == 1
    zoom = ax.child_axes[0]
    closed = case.responses["impulse_closed"].tip_norm * 1e3
    opened = case.responses["impulse_open"].tip_norm * 1e3
    # in the zoom the closed loop fills the height; in the main axes it is < half of it
    assert zoom.get_ylim()[1] <= 1.2 * closed.max() and ax.get_ylim()[1] >= opened.max()
    np.testing.assert_array_equal(zoom.get_lines()[0].get_ydata(), closed)
    note = ax.texts[0].get_text()
    assert "mm" in note and not re.search(r"\d m\b", note)  # the axis's unit, mm
    assert "along Y" in ax.get_title() and "config 2" in ax.get_title()


def test_random_states_the_input(figures):
    ax = figures["figs"]["control_random"].axes[0]
    assert "X and Y" in ax.get_title() and "1 N RMS" in ax.get_title()


def test_robustness_markers_apart_tensions_in_newton(figures):
    fig, rob = figures["figs"]["robustness"], figures["rob"]
    ax = fig.axes[0]
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert all(t.endswith(" N") for t in ticks) and "0.98 N" in ticks[1]
    # no two markers of different series closer than their radii (display px)
    marks = []
    for a in fig.axes:
        for k, ln in enumerate(a.get_lines()):
            if ln.get_marker() in (None, "None", ""):
                continue
            p = a.transData.transform(ln.get_xydata())
            p = p[np.isfinite(p).all(axis=1)]
            r = ln.get_markersize() * fig.dpi / 72.0 / 2
            marks += [(id(ln), q, r) for q in p]
    for i, (la, pa, ra) in enumerate(marks):
        for lb, pb, rb in marks[i + 1:]:
            if la != lb:
                assert np.hypot(*(pa - pb)) >= ra + rb, "two markers hide each other"
    rows = report._robustness_rows(rob.as_dict())
    for row, stable in zip(rows, rob.stable):
        assert (row[-3:] == ("unstable",) * 3) == (not stable)
        if not stable:
            assert row[2] == "**no**" and row[3] == row[4] == "-"
    assert not rob.stable[0]  # config 1 (no tension): the GM 13.1 dB row


def test_report_saves_the_same_pixels_as_a_tight_savefig(tmp_path):
    # report._fig measures the tight box itself (one draw instead of two): the PNG must be
    # the one savefig(bbox_inches="tight") writes, pixel for pixel (size and content), with
    # and without a layout engine
    from PIL import Image

    def weights():
        ax = casbeam.plot_weights(casbeam.paper_weights())
        ax.set_title("weights\nsecond title line", fontsize="medium")
        return ax.figure

    def constrained():
        fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
        ax.plot([0, 1], [0, 2], label="a line")
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))   # outside the axes
        fig.colorbar(ax.imshow([[0, 1], [1, 0]]), ax=ax, label="colour [-]")
        return fig

    for make in (weights, constrained):
        ref = make()
        ref.savefig(tmp_path / "ref.png", dpi=DPI, bbox_inches="tight")
        plt.close(ref)
        assert report._fig(tmp_path / "fast.png", make()) == "fast.png"
        a, b = (np.asarray(Image.open(tmp_path / f)) for f in ("ref.png", "fast.png"))
        assert a.shape == b.shape and np.array_equal(a, b), make.__name__
